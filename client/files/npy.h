// NumPy's .npy format, version 1.0 (numpy/lib/format.py): the 6-byte magic
// "\x93NUMPY", version bytes 1 0, a uint16 little-endian header length, then
// an ASCII dict {'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }
// padded with spaces and ended by '\n' so that the data starts at a multiple
// of 64 bytes. The data follows in C order (last index fastest).
//
// Example:
//   std::string file = NpyHeader(NpyDtype::kFloat32, {frames, n, 3});
//   file.append(bytes_of_the_floats);

#ifndef EDDY_CLIENT_FILES_NPY_H_
#define EDDY_CLIENT_FILES_NPY_H_

#include <cstdint>
#include <string>
#include <vector>

namespace eddy::files {

// The element types eddy writes, all little-endian.
enum class NpyDtype { kFloat32, kFloat64, kInt64, kUint64 };

// "<f4", "<f8", "<i8", "<u8".
const char* NpyDescr(NpyDtype dtype);
// 4 or 8.
int NpyElementBytes(NpyDtype dtype);

// The header of a .npy file holding a C-order array of `shape` (a shape of
// no axes is a scalar). Its size is a multiple of 64 and below 65536 + 10
// for any shape of up to 32 axes.
std::string NpyHeader(NpyDtype dtype, const std::vector<uint64_t>& shape);

}  // namespace eddy::files

#endif  // EDDY_CLIENT_FILES_NPY_H_

#include "client/files/npy.h"

#include "absl/strings/str_cat.h"

namespace eddy::files {

const char* NpyDescr(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kFloat32:
      return "<f4";
    case NpyDtype::kFloat64:
      return "<f8";
    case NpyDtype::kInt64:
      return "<i8";
    case NpyDtype::kUint64:
      return "<u8";
  }
  return "";
}

int NpyElementBytes(NpyDtype dtype) { return dtype == NpyDtype::kFloat32 ? 4 : 8; }

std::string NpyHeader(NpyDtype dtype, const std::vector<uint64_t>& shape) {
  // A one-axis shape is written "(n,)", as Python spells a 1-tuple.
  std::string dims;
  for (size_t k = 0; k < shape.size(); ++k) {
    absl::StrAppend(&dims, k ? ", " : "", shape[k]);
  }
  if (shape.size() == 1) dims += ",";
  std::string dict = absl::StrCat("{'descr': '", NpyDescr(dtype),
                                  "', 'fortran_order': False, 'shape': (", dims, "), }");
  // magic (6) + version (2) + length (2) + dict + padding + '\n' = k * 64.
  const size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string header("\x93NUMPY\x01\x00", 8);
  header.push_back(static_cast<char>(dict.size() & 0xff));
  header.push_back(static_cast<char>(dict.size() >> 8));
  return header + dict;
}

}  // namespace eddy::files

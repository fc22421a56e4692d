// Little-endian scalars appended to a byte string, independent of the
// host's byte order, and the host-order assumption of the array writers.

#ifndef EDDY_CLIENT_FILES_LITTLE_ENDIAN_H_
#define EDDY_CLIENT_FILES_LITTLE_ENDIAN_H_

#include <cstdint>
#include <cstring>
#include <string>

namespace eddy::files {

// The array writers copy float and integer arrays as they are in memory.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "eddy's file writers assume a little-endian host");

// Appends `value`'s bytes, least significant first.
template <typename T>
void PutLe(std::string* out, T value) {
  static_assert(sizeof(T) <= 8);
  uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof(T));
  for (size_t i = 0; i < sizeof(T); ++i)
    out->push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
}

// The bytes of `count` elements at `data`, as they are in memory.
template <typename T>
std::string Bytes(const T* data, size_t count) {
  return std::string(reinterpret_cast<const char*>(data), count * sizeof(T));
}

}  // namespace eddy::files

#endif  // EDDY_CLIENT_FILES_LITTLE_ENDIAN_H_

// PNG files through libpng: 8-bit gray or RGB, no interlacing.

#ifndef EDDY_CLIENT_RENDER_PNG_H_
#define EDDY_CLIENT_RENDER_PNG_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/render/image.h"

namespace eddy::render {

// Writes `image` (1 channel = gray, 3 = RGB) to `path`, replacing it.
// INVALID_ARGUMENT for an empty image, UNAVAILABLE if the file cannot be
// written.
absl::Status WritePng(const std::string& path, const Image& image);

// Reads an 8-bit (or lower, expanded) gray or RGB PNG; alpha is dropped and
// palettes are expanded to RGB. NOT_FOUND if the file cannot be opened,
// DATA_LOSS if it is not a PNG libpng can decode.
absl::StatusOr<Image> ReadPng(const std::string& path);

}  // namespace eddy::render

#endif  // EDDY_CLIENT_RENDER_PNG_H_

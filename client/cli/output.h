// The files commands write besides plain PNGs (render::WritePng): text
// (CSV, SVG), protobuf JSON and plots. Each replaces `path`; UNAVAILABLE
// when it cannot write it.

#ifndef EDDY_CLIENT_CLI_OUTPUT_H_
#define EDDY_CLIENT_CLI_OUTPUT_H_

#include <string>

#include "absl/status/status.h"
#include "client/render/plot.h"
#include "google/protobuf/message.h"

namespace eddy::cli {

// Writes `text` byte for byte.
absl::Status WriteTextFile(const std::string& path, const std::string& text);

// Writes `message` as one line of protobuf JSON (ToJson) and a newline.
absl::Status WriteJsonFile(const std::string& path, const google::protobuf::Message& message);

// Writes `plot` as SVG if `path` ends in .svg, else as PNG.
absl::Status WritePlotFile(const std::string& path, const render::Plot& plot);
absl::Status WritePlotFile(const std::string& path, const render::PlotGrid& grid);

// OK if `path` (--out of a command that draws a picture) is given and ends
// in .png, else INVALID_ARGUMENT naming --out.
absl::Status CheckPngOut(const std::string& path);

}  // namespace eddy::cli

#endif  // EDDY_CLIENT_CLI_OUTPUT_H_

#include "client/cli/output.h"

#include <fstream>

#include "absl/strings/str_cat.h"
#include "client/cli/command.h"
#include "client/cli/parse.h"
#include "client/render/png.h"

namespace eddy::cli {

absl::Status WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) return absl::UnavailableError(absl::StrCat("cannot write ", path));
  return absl::OkStatus();
}

absl::Status WriteJsonFile(const std::string& path, const google::protobuf::Message& message) {
  return WriteTextFile(path, ToJson(message) + "\n");
}

absl::Status WritePlotFile(const std::string& path, const render::Plot& plot) {
  if (Extension(path) == "svg") return WriteTextFile(path, render::RenderPlotSvg(plot));
  return render::WritePng(path, render::RenderPlotImage(plot));
}

absl::Status WritePlotFile(const std::string& path, const render::PlotGrid& grid) {
  if (Extension(path) == "svg") return WriteTextFile(path, render::RenderPlotGridSvg(grid));
  return render::WritePng(path, render::RenderPlotGridImage(grid));
}

absl::Status CheckPngOut(const std::string& path) {
  if (path.empty()) return absl::InvalidArgumentError("--out FILE.png is required");
  if (Extension(path) != "png") {
    return absl::InvalidArgumentError(absl::StrCat("--out: '", path, "' must end in .png"));
  }
  return absl::OkStatus();
}

}  // namespace eddy::cli

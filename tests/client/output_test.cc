// The file writers commands share: text, protobuf JSON, plots, and the
// --out FILE.png check of the commands that draw one picture.

#include "client/cli/output.h"

#include <fstream>

#include "client/render/png.h"
#include "eddy/v1/studies.pb.h"
#include "gtest/gtest.h"
#include "tests/client/test_files.h"

namespace eddy::cli {
namespace {

using ::eddy::testing::ReadFile;
using ::eddy::testing::TempPath;
TEST(WriteTextFile, ReplacesTheFileByteForByte) {
  const std::string path = TempPath("text.csv");
  ASSERT_TRUE(WriteTextFile(path, "a much longer first version\n").ok());
  ASSERT_TRUE(WriteTextFile(path, std::string("x\r\n\0y", 5)).ok());
  EXPECT_EQ(ReadFile(path), std::string("x\r\n\0y", 5));
  absl::Status s = WriteTextFile("/nonexistent/dir/a.csv", "x");
  EXPECT_EQ(s.code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(s.message().find("cannot write /nonexistent/dir/a.csv"), absl::string_view::npos);
}

TEST(WriteJsonFile, OneLineOfProtobufJson) {
  v1::StudyRow row;
  row.set_steps(16);
  row.set_h(0.5);
  ASSERT_TRUE(WriteJsonFile(TempPath("row.json"), row).ok());
  EXPECT_EQ(ReadFile(TempPath("row.json")), "{\"steps\":\"16\",\"h\":0.5}\n");
}

TEST(WritePlotFile, SvgByExtensionElsePng) {
  render::Plot plot;
  plot.title = "t";
  plot.series.push_back({"rk4", {0.1, 0.2}, {1e-4, 2e-3}, {}});
  ASSERT_TRUE(WritePlotFile(TempPath("plot.SVG"), plot).ok());
  EXPECT_EQ(ReadFile(TempPath("plot.SVG")), render::RenderPlotSvg(plot));
  ASSERT_TRUE(WritePlotFile(TempPath("plot.png"), plot).ok());
  absl::StatusOr<render::Image> png = render::ReadPng(TempPath("plot.png"));
  ASSERT_TRUE(png.ok()) << png.status();
  EXPECT_EQ(png->width(), plot.width);
  EXPECT_EQ(png->height(), plot.height);
  EXPECT_FALSE(WritePlotFile("/nonexistent/dir/p.svg", plot).ok());
}

TEST(CheckPngOut, RequiresAPngPath) {
  EXPECT_TRUE(CheckPngOut("a/b.PNG").ok());
  EXPECT_NE(CheckPngOut("").message().find("--out FILE.png is required"), absl::string_view::npos);
  EXPECT_NE(CheckPngOut("b.jpg").message().find("--out: 'b.jpg' must end in .png"),
            absl::string_view::npos);
}

}  // namespace
}  // namespace eddy::cli

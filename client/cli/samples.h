// Where `eddy sample noise|velocity` samples — a grid (--grid, --bounds) or
// a point list (--points) — and the per-sample outputs both commands share:
// CSV files, aligned tables and grid images.
//
// Example:
//   absl::StatusOr<Where> where = BuildWhere(flags, where_flags, 2, /*image=*/false);
//   SetWhere(*where, &request);
//   ... call ...
//   std::string csv = SamplesCsv(*where, response.count(),
//                                {{"value", [&](uint64_t i) { return response.values(i); },
//                                  FormatG12}});

#ifndef EDDY_CLIENT_CLI_SAMPLES_H_
#define EDDY_CLIENT_CLI_SAMPLES_H_

#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/cli/command.h"
#include "client/cli/flags.h"
#include "client/render/image.h"
#include "eddy/v1/fields.pb.h"
#include "google/protobuf/message.h"

namespace eddy::cli {

// "x", "y", "z", "w": the names of axes 0 to 3.
extern const char* const kAxisNames[4];

// --grid / --bounds / --points.
struct WhereFlags {
  std::string grid = "512x512";
  std::string bounds;
  std::string points;
};
void AddWhereFlags(FlagSet& flags, WhereFlags* values, const std::string& default_bounds);

// The samples of one request: a grid or a point list in `dimension` D.
struct Where {
  int dimension = 0;
  bool is_grid = true;
  v1::Grid grid;
  v1::PointList points;
  // With an image: the two grid axes with more than one sample (its x, y).
  int ax = 0, ay = 1;
};

// The samples the flags ask for in `dimension` D (2 to 4): the grid (axis 0
// fastest, missing axes 1 sample, an axis of one sample at its min bound) or
// the points read from the --points file or stdin. With `image`, the grid
// must have exactly two axes of more than one sample. INVALID_ARGUMENT (or
// NOT_FOUND for a missing file) names the flag.
absl::StatusOr<Where> BuildWhere(const FlagSet& flags, const WhereFlags& values, int dimension,
                                 bool image);

// Puts where's grid or points into a SampleNoiseRequest or
// SampleVelocityRequest.
template <typename Request>
void SetWhere(const Where& where, Request* request) {
  if (where.is_grid) {
    *request->mutable_grid() = where.grid;
  } else {
    *request->mutable_points() = where.points;
  }
}

// The grid for people: "512x512 grid, x in [0, 8], y in [0, 8]".
std::string GridText(const Where& where);

// How columns print a number: %.12g, %.6g, %.6f, %.2e.
std::string FormatG12(double value);
std::string FormatG6(double value);
std::string FormatF6(double value);
std::string FormatE2(double value);

// One column of per-sample output beside the coordinates.
struct SampleColumn {
  std::string header;
  std::function<double(uint64_t sample)> value;
  std::string (*format)(double);
};

// A CSV file's text: the header line "x,y[,z[,w]],<headers>", then one line
// per sample: its coordinates (%.9g) and the columns.
std::string SamplesCsv(const Where& where, uint64_t count,
                       const std::vector<SampleColumn>& columns);

// The same as an aligned table on `out`, coordinates to 6 digits.
void PrintSamplesTable(std::ostream& out, const Where& where, uint64_t count,
                       const std::vector<SampleColumn>& columns);

// The sample shown at pixel (px, py) of the grid's image; row 0 is the top
// (max y). REQUIRES: where is a grid with image axes (BuildWhere(image)).
uint64_t PixelSample(const Where& where, int px, int py);

// An image of the grid's image axes with `channels` (1 or 3), each pixel
// coloured by color(PixelSample(...)).
render::Image GridImage(const Where& where, int channels,
                        const std::function<render::Rgb(uint64_t sample)>& color);

// One --out format of a sample command, for its help and its checks.
struct SampleFormat {
  const char* extension;  // lowercase, without the dot
  const char* help;       // one line for --help
  bool needs_grid;        // refused with --points
};
// .png, .csv and .json: what every sample command writes (WriteSampleFile).
extern const std::vector<SampleFormat> kSampleFormats;

// The entry of `formats` for path's extension, or nullptr.
const SampleFormat* FindSampleFormat(const std::string& path,
                                     const std::vector<SampleFormat>& formats);
// ".png, .csv or .json".
std::string SampleExtensionList(const std::vector<SampleFormat>& formats);
// "  .png   <help>" per format, joined by newlines.
std::string SampleFormatsHelp(const std::vector<SampleFormat>& formats);

// OK if `path` is empty or ends in one of `formats` (what --out takes),
// else INVALID_ARGUMENT naming --out and the extensions.
absl::Status CheckSampleOut(const std::string& path,
                            const std::vector<SampleFormat>& formats = kSampleFormats);

// Writes a sample command's answer to `path` by its extension: .png the
// image(), .csv the csv() text, .json the response; nothing for "".
absl::Status WriteSampleFile(const std::string& path, const std::function<render::Image()>& image,
                             const std::function<std::string()>& csv,
                             const google::protobuf::Message& response);

// Prints a sample command's answer: with --json the response (unless it
// went to `out_path`); for a grid or a file the `summary` line and "wrote
// PATH"; for points without a file a table of `table_columns`.
void PrintSamples(CommandContext& ctx, const std::string& out_path, const Where& where,
                  const google::protobuf::Message& response, const std::string& summary,
                  uint64_t count, const std::vector<SampleColumn>& table_columns);

// The root mean square of |v| over a velocity response's samples (every
// component of every velocity squared, over the count); 0 for none.
double RmsSpeed(const v1::SampleVelocityResponse& response);

}  // namespace eddy::cli

#endif  // EDDY_CLIENT_CLI_SAMPLES_H_

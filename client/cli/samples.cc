#include "client/cli/samples.h"

#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/cli/output.h"
#include "client/cli/parse.h"
#include "client/render/png.h"

namespace eddy::cli {

const char* const kAxisNames[4] = {"x", "y", "z", "w"};

void AddWhereFlags(FlagSet& flags, WhereFlags* w, const std::string& default_bounds) {
  w->bounds = default_bounds;
  flags.AddString("grid", &w->grid, "grid counts, axis 0 fastest; missing axes get 1 sample",
                  "NXxNY[xNZ]");
  flags.AddString("bounds", &w->bounds, "grid corners (missing coordinates are 0)",
                  "X0,Y0[,Z0]:X1,Y1[,Z1]");
  flags.AddString("points", &w->points,
                  "sample at points read from FILE (or - for stdin): D numbers per point, "
                  "separated by spaces, commas or newlines",
                  "FILE|-");
}

namespace {

absl::StatusOr<Where> PointsWhere(const WhereFlags& w, int dimension) {
  std::string text;
  if (w.points == "-") {
    text.assign(std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>());
  } else {
    std::ifstream in(w.points);
    if (!in) return absl::NotFoundError(absl::StrCat("--points: cannot open ", w.points));
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  absl::StatusOr<std::vector<double>> coords =
      ParsePointText(w.points == "-" ? "stdin" : w.points, text, dimension);
  if (!coords.ok()) return coords.status();
  Where where;
  where.dimension = dimension;
  where.is_grid = false;
  where.points.set_dimension(dimension);
  for (double c : *coords) where.points.add_coords(c);
  return where;
}

absl::StatusOr<Where> GridWhere(const WhereFlags& w, int dimension) {
  absl::StatusOr<std::vector<uint32_t>> counts = ParseGridCounts("grid", w.grid);
  if (!counts.ok()) return counts.status();
  if (static_cast<int>(counts->size()) > dimension) {
    return absl::InvalidArgumentError(absl::StrCat("--grid ", w.grid, " has ", counts->size(),
                                                   " axes but the dimension is ", dimension));
  }
  counts->resize(dimension, 1);
  absl::StatusOr<Bounds> bounds = ParseBounds("bounds", w.bounds);
  if (!bounds.ok()) return bounds.status();
  Where where;
  where.dimension = dimension;
  for (int k = 0; k < dimension; ++k) {
    where.grid.add_counts((*counts)[k]);
    where.grid.add_min(bounds->min[k]);
    where.grid.add_max((*counts)[k] > 1 ? bounds->max[k] : bounds->min[k]);
  }
  return where;
}

// Sets where's image axes: the two grid axes with more than one sample.
absl::Status FindImageAxes(Where* where) {
  if (!where->is_grid) return absl::InvalidArgumentError("a PNG needs --grid, not --points");
  std::vector<int> axes;
  for (int k = 0; k < where->grid.counts_size(); ++k) {
    if (where->grid.counts(k) > 1) axes.push_back(k);
  }
  if (axes.size() != 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        "a PNG needs a grid with exactly two axes of more than one sample, like 512x512 or "
        "512x1x512; got ",
        absl::StrJoin(where->grid.counts(), "x")));
  }
  where->ax = axes[0];
  where->ay = axes[1];
  return absl::OkStatus();
}

// The coordinates of sample i.
void SampleCoords(const Where& where, uint64_t i, double* out) {
  const int d = where.dimension;
  if (!where.is_grid) {
    for (int k = 0; k < d; ++k) out[k] = where.points.coords(i * d + k);
    return;
  }
  uint64_t rest = i;
  for (int k = 0; k < d; ++k) {
    const uint32_t n = where.grid.counts(k);
    const uint64_t idx = rest % n;
    rest /= n;
    out[k] = n > 1 ? where.grid.min(k) + (where.grid.max(k) - where.grid.min(k)) * idx / (n - 1)
                   : where.grid.min(k);
  }
}

std::vector<std::string> AxisNames(int dimension) {
  return std::vector<std::string>(kAxisNames, kAxisNames + dimension);
}

}  // namespace

absl::StatusOr<Where> BuildWhere(const FlagSet& flags, const WhereFlags& w, int dimension,
                                 bool image) {
  if (flags.IsSet("points") && flags.IsSet("grid")) {
    return absl::InvalidArgumentError("give --grid or --points, not both");
  }
  absl::StatusOr<Where> where =
      flags.IsSet("points") ? PointsWhere(w, dimension) : GridWhere(w, dimension);
  if (!where.ok() || !image) return where;
  if (absl::Status s = FindImageAxes(&*where); !s.ok()) return s;
  return where;
}

std::string GridText(const Where& where) {
  std::vector<std::string> axes;
  for (int k = 0; k < where.grid.counts_size(); ++k) {
    axes.push_back(
        where.grid.counts(k) > 1
            ? absl::StrFormat("%s in [%g, %g]", kAxisNames[k], where.grid.min(k), where.grid.max(k))
            : absl::StrFormat("%s = %g", kAxisNames[k], where.grid.min(k)));
  }
  return absl::StrCat(absl::StrJoin(where.grid.counts(), "x"), " grid, ",
                      absl::StrJoin(axes, ", "));
}

std::string FormatG12(double value) { return absl::StrFormat("%.12g", value); }
std::string FormatG6(double value) { return absl::StrFormat("%.6g", value); }
std::string FormatF6(double value) { return absl::StrFormat("%.6f", value); }
std::string FormatE2(double value) { return absl::StrFormat("%.2e", value); }

std::string SamplesCsv(const Where& where, uint64_t count,
                       const std::vector<SampleColumn>& columns) {
  const int d = where.dimension;
  std::string text = absl::StrJoin(AxisNames(d), ",");
  for (const SampleColumn& c : columns) absl::StrAppend(&text, ",", c.header);
  text += "\n";
  double coords[4];
  for (uint64_t i = 0; i < count; ++i) {
    SampleCoords(where, i, coords);
    for (int k = 0; k < d; ++k) absl::StrAppendFormat(&text, "%s%.9g", k ? "," : "", coords[k]);
    for (const SampleColumn& c : columns) absl::StrAppend(&text, ",", c.format(c.value(i)));
    text += "\n";
  }
  return text;
}

void PrintSamplesTable(std::ostream& out, const Where& where, uint64_t count,
                       const std::vector<SampleColumn>& columns) {
  const int d = where.dimension;
  Table table;
  std::vector<std::string> header = AxisNames(d);
  for (const SampleColumn& c : columns) header.push_back(c.header);
  table.AddRow(header);
  double coords[4];
  for (uint64_t i = 0; i < count; ++i) {
    SampleCoords(where, i, coords);
    std::vector<std::string> row;
    for (int k = 0; k < d; ++k) row.push_back(FormatNumber(coords[k], 6));
    for (const SampleColumn& c : columns) row.push_back(c.format(c.value(i)));
    table.AddRow(row);
  }
  table.Print(out);
}

uint64_t PixelSample(const Where& where, int px, int py) {
  uint64_t stride = 1, index = 0;
  const int height = static_cast<int>(where.grid.counts(where.ay));
  for (int k = 0; k < where.grid.counts_size(); ++k) {
    if (k == where.ax) index += stride * px;
    if (k == where.ay) index += stride * (height - 1 - py);
    stride *= where.grid.counts(k);
  }
  return index;
}

render::Image GridImage(const Where& where, int channels,
                        const std::function<render::Rgb(uint64_t sample)>& color) {
  const int w = static_cast<int>(where.grid.counts(where.ax));
  const int h = static_cast<int>(where.grid.counts(where.ay));
  render::Image image(w, h, channels);
  for (int py = 0; py < h; ++py) {
    for (int px = 0; px < w; ++px) image.Set(px, py, color(PixelSample(where, px, py)));
  }
  return image;
}

const std::vector<SampleFormat> kSampleFormats = {
    {"png", "a picture of a 2D grid (or of a slice with two axes of more than one sample)", true},
    {"csv", "a header line, then the coordinates and values of each sample", false},
    {"json", "the response as protobuf JSON", false},
};

const SampleFormat* FindSampleFormat(const std::string& path,
                                     const std::vector<SampleFormat>& formats) {
  const std::string ext = Extension(path);
  for (const SampleFormat& f : formats) {
    if (ext == f.extension) return &f;
  }
  return nullptr;
}

std::string SampleExtensionList(const std::vector<SampleFormat>& formats) {
  std::vector<std::string> names;
  for (const SampleFormat& f : formats) names.push_back(absl::StrCat(".", f.extension));
  const std::string last = names.back();
  names.pop_back();
  return absl::StrCat(absl::StrJoin(names, ", "), " or ", last);
}

std::string SampleFormatsHelp(const std::vector<SampleFormat>& formats) {
  std::vector<std::string> lines;
  for (const SampleFormat& f : formats) {
    lines.push_back(absl::StrFormat("  %-6s %s", absl::StrCat(".", f.extension), f.help));
  }
  return absl::StrJoin(lines, "\n");
}

absl::Status CheckSampleOut(const std::string& path, const std::vector<SampleFormat>& formats) {
  if (path.empty() || FindSampleFormat(path, formats) != nullptr) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat("--out: '", path, "' must end in ", SampleExtensionList(formats)));
}

absl::Status WriteSampleFile(const std::string& path, const std::function<render::Image()>& image,
                             const std::function<std::string()>& csv,
                             const google::protobuf::Message& response) {
  const std::string ext = Extension(path);
  if (ext == "png") return render::WritePng(path, image());
  if (ext == "csv") return WriteTextFile(path, csv());
  if (ext == "json") return WriteJsonFile(path, response);
  return absl::OkStatus();
}

void PrintSamples(CommandContext& ctx, const std::string& out_path, const Where& where,
                  const google::protobuf::Message& response, const std::string& summary,
                  uint64_t count, const std::vector<SampleColumn>& table_columns) {
  if (ctx.json()) {
    if (out_path.empty()) ctx.PrintJson(response);
  } else if (!out_path.empty() || where.is_grid) {
    ctx.out() << summary << "\n";
    if (!out_path.empty()) ctx.out() << "wrote " << out_path << "\n";
  } else {
    PrintSamplesTable(ctx.out(), where, count, table_columns);
  }
}

double RmsSpeed(const v1::SampleVelocityResponse& response) {
  if (response.count() == 0) return 0;
  double sum = 0;
  for (double v : response.velocities()) sum += v * v;
  return std::sqrt(sum / static_cast<double>(response.count()));
}

}  // namespace eddy::cli

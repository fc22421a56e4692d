// eddy sample noise|velocity: sample on a grid or at points; print a
// summary or rows, or write a PNG, CSV or JSON file. Each command reads as
// flags -> query (the request and how to show its answer) -> call -> output.

#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/cli/commands.h"
#include "client/cli/field_files.h"
#include "client/cli/field_flags.h"
#include "client/cli/parse.h"
#include "client/cli/samples.h"
#include "client/render/colormap.h"
#include "client/render/raster.h"
#include "eddy/v1/fields.grpc.pb.h"

namespace eddy::cli {
namespace {

// --- sample noise ------------------------------------------------------------

struct NoiseFlags {
  std::string kind = "perlin";
  int32_t dimension = 3;
  uint64_t seed = 0;
  FbmFlags fbm;
  WhereFlags where;
  bool gradient = false;
  std::string out_path;
  std::string colormap = "gray";
  std::string range;
};

void AddNoiseFlags(FlagSet& flags, NoiseFlags* f) {
  flags.AddString("kind", &f->kind,
                  "perlin, fbm (any fBm flag implies fbm) or nearest (each point the linear "
                  "function of its nearest lattice point's gradient: no interpolation)",
                  "KIND");
  flags.AddInt("dimension", &f->dimension, "2, 3 or 4 (3D + time)", "D");
  flags.AddInt("seed", &f->seed, "noise seed; 0 = Perlin's reference permutation");
  AddFbmFlags(flags, &f->fbm);
  AddWhereFlags(flags, &f->where, "0,0:8,8");
  flags.AddBool("gradient", &f->gradient, "also return the analytic gradient");
  flags.AddString("out", &f->out_path,
                  absl::StrCat("write FILE", SampleExtensionList(kSampleFormats)), "FILE");
  flags.AddString("colormap", &f->colormap, "PNG colours: gray or viridis", "MAP");
  flags.AddString("range", &f->range, "PNG value range mapped to black..white", "LO,HI",
                  "the sampled min,max");
}

// A `sample noise` command line, parsed: the request and how to draw its
// answer.
struct NoiseQuery {
  v1::SampleNoiseRequest request;
  Where where;
  render::ColorMap map = render::ColorMap::kGray;
  std::vector<double> range;  // --range: PNG black and white; empty = sampled min, max
};

absl::Status BuildNoiseQuery(const FlagSet& flags, const NoiseFlags& f, NoiseQuery* q) {
  if (f.dimension < 2 || f.dimension > 4) {
    return absl::InvalidArgumentError(
        absl::StrCat("--dimension must be 2, 3 or 4, got ", f.dimension));
  }
  static constexpr std::pair<const char*, v1::NoiseKind> kKinds[] = {
      {"perlin", v1::NOISE_KIND_PERLIN},
      {"fbm", v1::NOISE_KIND_FBM},
      {"nearest", v1::NOISE_KIND_NEAREST_GRADIENT}};
  v1::NoiseKind kind = v1::NOISE_KIND_UNSPECIFIED;
  for (const auto& [name, value] : kKinds) {
    if (f.kind == name) kind = value;
  }
  if (kind == v1::NOISE_KIND_UNSPECIFIED) {
    return absl::InvalidArgumentError(
        absl::StrCat("--kind: unknown value '", f.kind, "'; expected perlin, fbm or nearest"));
  }
  if (kind == v1::NOISE_KIND_NEAREST_GRADIENT && AnyFbmFlagSet(flags)) {
    return absl::InvalidArgumentError("--kind nearest takes no fBm flags (it is one octave)");
  }
  if (kind == v1::NOISE_KIND_PERLIN && AnyFbmFlagSet(flags)) kind = v1::NOISE_KIND_FBM;
  if (!render::ParseColorMap(f.colormap, &q->map)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--colormap: unknown value '", f.colormap, "'; expected gray or viridis"));
  }
  if (absl::Status s = CheckSampleOut(f.out_path); !s.ok()) return s;
  if (flags.IsSet("range")) {
    absl::StatusOr<std::vector<double>> range = ParseNumbers("range", f.range, 2, 2);
    if (!range.ok()) return range.status();
    q->range = *range;
  }
  v1::SampleNoiseRequest& r = q->request;
  r.set_kind(kind);
  r.set_dimension(f.dimension);
  r.set_seed(f.seed);
  r.set_gradient(f.gradient);
  if (absl::Status s = BuildFbm(flags, f.fbm, r.mutable_fbm()); !s.ok()) return s;
  absl::StatusOr<Where> where =
      BuildWhere(flags, f.where, f.dimension, Extension(f.out_path) == "png");
  if (!where.ok()) return where.status();
  q->where = *std::move(where);
  SetWhere(q->where, &r);
  return absl::OkStatus();
}

// The sampled values' range and mean (inf, 0, -inf for no samples).
struct ValueStats {
  double lo = INFINITY, hi = -INFINITY, mean = 0;
};

ValueStats NoiseStats(const v1::SampleNoiseResponse& r) {
  ValueStats stats;
  double sum = 0;
  for (double v : r.values()) {
    stats.lo = std::min(stats.lo, v);
    stats.hi = std::max(stats.hi, v);
    sum += v;
  }
  stats.mean = r.count() ? sum / r.count() : 0.0;
  return stats;
}

// Values mapped from --range (or the sampled min..max) to the colour map.
render::Image NoiseImage(const NoiseQuery& q, const v1::SampleNoiseResponse& r) {
  const ValueStats stats = NoiseStats(r);
  const double black = q.range.empty() ? stats.lo : q.range[0];
  const double white = q.range.empty() ? stats.hi : q.range[1];
  const double span = white > black ? white - black : 1.0;
  return GridImage(q.where, q.map == render::ColorMap::kGray ? 1 : 3, [&](uint64_t i) {
    return render::MapColor(q.map, (r.values(i) - black) / span);
  });
}

// The value and, with --gradient, its derivatives: "value,dx,dy" in CSV,
// "VALUE d/dx d/dy" in tables.
std::vector<SampleColumn> NoiseColumns(const NoiseQuery& q, const v1::SampleNoiseResponse& r,
                                       bool table) {
  const int d = q.where.dimension;
  const auto format = table ? FormatF6 : FormatG12;
  std::vector<SampleColumn> columns = {
      {table ? "VALUE" : "value", [&r](uint64_t i) { return r.values(i); }, format}};
  for (int k = 0; q.request.gradient() && k < d; ++k) {
    columns.push_back({absl::StrCat(table ? "d/d" : "d", kAxisNames[k]),
                       [&r, d, k](uint64_t i) { return r.gradients(i * d + k); }, format});
  }
  return columns;
}

std::string NoiseSummary(const NoiseQuery& q, const v1::SampleNoiseResponse& r) {
  const ValueStats stats = NoiseStats(r);
  return absl::StrFormat("%d %s samples%s: min %.4f, mean %.4f, max %.4f", r.count(),
                         q.request.kind() == v1::NOISE_KIND_FBM ? "fBm"
                         : q.request.kind() == v1::NOISE_KIND_NEAREST_GRADIENT
                             ? "nearest-gradient"
                             : "Perlin",
                         q.where.is_grid ? " on a " + GridText(q.where) : "", stats.lo, stats.mean,
                         stats.hi);
}

// --- sample velocity ---------------------------------------------------------

// What --out takes: the common formats and the field files.
const std::vector<SampleFormat>& VelocityFormats() {
  static const std::vector<SampleFormat>* formats = [] {
    auto* all = new std::vector<SampleFormat>(kSampleFormats);
    all->insert(all->end(), kFieldFileFormats.begin(), kFieldFileFormats.end());
    return all;
  }();
  return *formats;
}

struct VelocityFlags {
  FieldFlags field;
  double time = 0;
  WhereFlags where;
  bool jacobian = false;
  bool divergence = false;
  std::string out_path;
  bool arrows = false;
  int32_t arrow_spacing = 24;
};

void AddVelocityFlags(FlagSet& flags, VelocityFlags* f) {
  AddFieldFlags(flags, &f->field);
  flags.AddDouble("time", &f->time, "simulated time of the sample", "SECONDS");
  AddWhereFlags(flags, &f->where, "-2,-2:2,2");
  flags.AddBool("jacobian", &f->jacobian, "also return dv_i/dx_j");
  flags.AddBool("divergence", &f->divergence, "also return the divergence");
  flags.AddString("out", &f->out_path,
                  absl::StrCat("write FILE", SampleExtensionList(VelocityFormats())), "FILE");
  flags.AddBool("arrows", &f->arrows, "PNG: draw velocity arrows on a lattice");
  flags.AddInt("arrow-spacing", &f->arrow_spacing, "PNG: pixels between arrows", "PX");
}

// A `sample velocity` command line, parsed.
struct VelocityQuery {
  v1::SampleVelocityRequest request;
  Where where;
  bool arrows = false;
  int arrow_spacing = 24;  // pixels
};

absl::Status BuildVelocityQuery(const FlagSet& flags, const VelocityFlags& f, VelocityQuery* q) {
  if (absl::Status s = CheckSampleOut(f.out_path, VelocityFormats()); !s.ok()) return s;
  if (f.arrow_spacing < 4) {
    return absl::InvalidArgumentError(
        absl::StrCat("--arrow-spacing must be >= 4, got ", f.arrow_spacing));
  }
  v1::SampleVelocityRequest& r = q->request;
  if (absl::Status s = BuildField(flags, f.field, r.mutable_field()); !s.ok()) return s;
  const int d = f.field.dimension;
  if (d != 2 && d != 3) {
    return absl::InvalidArgumentError(absl::StrCat("--dimension must be 2 or 3, got ", d));
  }
  r.set_time(f.time);
  r.set_jacobian(f.jacobian);
  r.set_divergence(f.divergence);
  absl::StatusOr<Where> where = BuildWhere(flags, f.where, d, Extension(f.out_path) == "png");
  if (!where.ok()) return where.status();
  q->where = *std::move(where);
  const SampleFormat* format = FindSampleFormat(f.out_path, VelocityFormats());
  if (format != nullptr && format->needs_grid && !q->where.is_grid) {
    return absl::InvalidArgumentError(
        absl::StrCat("--out: a .", format->extension, " needs --grid, not --points"));
  }
  SetWhere(q->where, &r);
  q->arrows = f.arrows;
  q->arrow_spacing = f.arrow_spacing;
  return absl::OkStatus();
}

// |v| of sample i.
double Speed(const v1::SampleVelocityResponse& r, int d, uint64_t i) {
  double s2 = 0;
  for (int k = 0; k < d; ++k) s2 += r.velocities(i * d + k) * r.velocities(i * d + k);
  return std::sqrt(s2);
}

struct SpeedStats {
  double mean_speed = 0, rms_speed = 0, max_speed = 0, max_divergence = 0;
};

SpeedStats VelocityStats(const VelocityQuery& q, const v1::SampleVelocityResponse& r) {
  SpeedStats stats;
  double sum = 0;
  for (uint64_t i = 0; i < r.count(); ++i) {
    const double speed = Speed(r, q.where.dimension, i);
    stats.max_speed = std::max(stats.max_speed, speed);
    sum += speed;
  }
  stats.mean_speed = r.count() ? sum / r.count() : 0.0;
  stats.rms_speed = RmsSpeed(r);
  for (double v : r.divergence())
    stats.max_divergence = std::max(stats.max_divergence, std::abs(v));
  return stats;
}

// Direction as hue and speed as brightness; with --arrows, velocity arrows
// on a lattice of --arrow-spacing pixels, scaled so the fastest is 0.9 of it.
render::Image VelocityImage(const VelocityQuery& q, const v1::SampleVelocityResponse& r) {
  const int d = q.where.dimension;
  const double max_speed = VelocityStats(q, r).max_speed;
  auto in_plane = [&](uint64_t i, double* u, double* v) {
    *u = r.velocities(i * d + q.where.ax);
    *v = r.velocities(i * d + q.where.ay);
  };
  render::Image image = GridImage(q.where, 3, [&](uint64_t i) {
    double u, v;
    in_plane(i, &u, &v);
    return render::DirectionColor(u, v, max_speed);
  });
  if (!q.arrows || !(max_speed > 0)) return image;
  const int sp = q.arrow_spacing;
  for (int py = sp / 2; py < image.height(); py += sp) {
    for (int px = sp / 2; px < image.width(); px += sp) {
      double u, v;
      in_plane(PixelSample(q.where, px, py), &u, &v);
      const double length = 0.9 * sp / max_speed;
      const double x1 = px + 0.5 + u * length, y1 = py + 0.5 - v * length;
      render::DrawArrow(image, px + 0.5, py + 0.5, x1, y1, {16, 16, 16}, 2.6, 6.5);
      render::DrawArrow(image, px + 0.5, py + 0.5, x1, y1, {250, 250, 250}, 1.1, 5);
    }
  }
  return image;
}

// CSV: "vx,vy[,divergence][,dvx/dx,...]"; tables: "Vx Vy |V| [DIV]".
std::vector<SampleColumn> VelocityColumns(const VelocityQuery& q,
                                          const v1::SampleVelocityResponse& r, bool table) {
  const int d = q.where.dimension;
  std::vector<SampleColumn> columns;
  for (int k = 0; k < d; ++k) {
    columns.push_back({absl::StrCat(table ? "V" : "v", kAxisNames[k]),
                       [&r, d, k](uint64_t i) { return r.velocities(i * d + k); },
                       table ? FormatF6 : FormatG12});
  }
  if (table) columns.push_back({"|V|", [&r, d](uint64_t i) { return Speed(r, d, i); }, FormatF6});
  if (q.request.divergence()) {
    columns.push_back({table ? "DIV" : "divergence", [&r](uint64_t i) { return r.divergence(i); },
                       table ? FormatE2 : FormatG6});
  }
  for (int i = 0; !table && q.request.jacobian() && i < d; ++i) {
    for (int j = 0; j < d; ++j) {
      columns.push_back({absl::StrCat("dv", kAxisNames[i], "/d", kAxisNames[j]),
                         [&r, d, k = i * d + j](uint64_t s) { return r.jacobians(s * d * d + k); },
                         FormatG12});
    }
  }
  return columns;
}

std::string VelocitySummary(const VelocityQuery& q, const v1::SampleVelocityResponse& r) {
  const SpeedStats stats = VelocityStats(q, r);
  std::string summary = absl::StrFormat(
      "%d velocity samples of %s%s: mean |v| %.4f, rms |v| %.4f, max |v| %.4f", r.count(),
      DescribeField(q.request.field()), q.where.is_grid ? " on a " + GridText(q.where) : "",
      stats.mean_speed, stats.rms_speed, stats.max_speed);
  if (q.request.divergence()) {
    absl::StrAppendFormat(&summary, ", max |div v| %.3g", stats.max_divergence);
  }
  return summary;
}

}  // namespace

int RunSampleNoise(CommandContext& ctx, const Args& args) {
  NoiseFlags f;
  FlagSet flags("eddy sample noise [flags]",
                "Samples gradient noise (Perlin 2002) or its fBm on a grid or at points.\n"
                "--out writes by extension (a .png is normalised to --range, or to the\n"
                "sampled min..max):\n" +
                    SampleFormatsHelp(kSampleFormats));
  AddNoiseFlags(flags, &f);
  if (int code = ctx.ParseFlagsOnly(flags, args); code >= 0) return code;
  NoiseQuery q;
  if (absl::Status s = BuildNoiseQuery(flags, f, &q); !s.ok()) return ctx.UsageError(flags, s);

  v1::SampleNoiseResponse response;
  auto stub = v1::Fields::NewStub(ctx.Channel());
  grpc::Status status =
      ctx.CallWithProgress("sampling", *stub, &v1::Fields::Stub::SampleNoise, q.request, &response);
  if (!status.ok()) return ctx.RpcError(status);

  if (absl::Status s = WriteSampleFile(
          f.out_path, [&] { return NoiseImage(q, response); },
          [&] { return SamplesCsv(q.where, response.count(), NoiseColumns(q, response, false)); },
          response);
      !s.ok()) {
    return ctx.Failure(s);
  }
  PrintSamples(ctx, f.out_path, q.where, response, NoiseSummary(q, response), response.count(),
               NoiseColumns(q, response, /*table=*/true));
  return kExitOk;
}

int RunSampleVelocity(CommandContext& ctx, const Args& args) {
  VelocityFlags f;
  FlagSet flags("eddy sample velocity [flags]",
                "Samples a velocity field (values, exact Jacobians, divergence) on a grid or\n"
                "at points. --out writes by extension (a .png colours a 2D grid by direction\n"
                "(hue) and speed (brightness), optionally with --arrows):\n" +
                    SampleFormatsHelp(VelocityFormats()));
  AddVelocityFlags(flags, &f);
  if (int code = ctx.ParseFlagsOnly(flags, args); code >= 0) return code;
  VelocityQuery q;
  if (absl::Status s = BuildVelocityQuery(flags, f, &q); !s.ok()) return ctx.UsageError(flags, s);

  v1::SampleVelocityResponse response;
  auto stub = v1::Fields::NewStub(ctx.Channel());
  grpc::Status status = ctx.CallWithProgress("sampling", *stub, &v1::Fields::Stub::SampleVelocity,
                                             q.request, &response);
  if (!status.ok()) return ctx.RpcError(status);

  if (absl::Status s = WriteFieldFile(f.out_path, q.where, f.time, response); !s.ok()) {
    return ctx.Failure(s);
  }
  if (absl::Status s = WriteSampleFile(
          f.out_path, [&] { return VelocityImage(q, response); },
          [&] {
            return SamplesCsv(q.where, response.count(), VelocityColumns(q, response, false));
          },
          response);
      !s.ok()) {
    return ctx.Failure(s);
  }
  PrintSamples(ctx, f.out_path, q.where, response, VelocitySummary(q, response), response.count(),
               VelocityColumns(q, response, /*table=*/true));
  return kExitOk;
}

}  // namespace eddy::cli

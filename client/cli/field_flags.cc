#include "client/cli/field_flags.h"

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/cli/parse.h"

namespace eddy::cli {
namespace {

constexpr const char* kFbmFlagNames[] = {"octaves",     "frequency", "lacunarity",   "gain",
                                         "spectrum",    "amplitude", "band-weights", "region",
                                         "region-gain", "fade"};
constexpr const char* kCurlOnlyFlagNames[] = {"seed", "time-scale", "sphere",
                                              "box",  "plane",      "influence"};
constexpr const char* kAnalyticFlagNames[] = {"field",        "wind",        "center",     "axis",
                                              "angular-rate", "circulation", "core-radius"};

template <size_t N>
bool AnySet(const FlagSet& flags, const char* const (&names)[N]) {
  for (const char* name : names) {
    if (flags.IsSet(name)) return true;
  }
  return false;
}

void SetVec3(v1::Vec3* out, double x, double y, double z) {
  out->set_x(x);
  out->set_y(y);
  out->set_z(z);
}

}  // namespace

std::string Vec3Text(const v1::Vec3& v) {
  return absl::StrFormat("(%g, %g, %g)", v.x(), v.y(), v.z());
}

void AddFbmFlags(FlagSet& flags, FbmFlags* v) {
  flags.AddInt("octaves", &v->octaves, "fBm bands, [1, 12]", "N");
  flags.AddDouble("frequency", &v->frequency, "base frequency f0, lattice cells per world unit",
                  "F", "1 (the default session field uses 0.5)");
  flags.AddDouble("lacunarity", &v->lacunarity, "frequency ratio between bands, [1.01, 16]");
  flags.AddDouble("gain", &v->gain, "amplitude ratio between bands (--spectrum gain), (0, 1.5]");
  flags.AddString("spectrum", &v->spectrum,
                  "band amplitudes: gain | kolmogorov (velocity ~ f^-5/6) | power:P (f^-P)",
                  "KIND");
  flags.AddDouble("amplitude", &v->amplitude, "potential amplitude of band 0, [0, 1e6]");
  flags.AddString("band-weights", &v->band_weights, "constant weight per band, e.g. 1,1,0.5,0.25",
                  "W,W,...", "all 1");
  flags.AddString("region", &v->region,
                  "turbulence region x,y,z,radius[,falloff]: bands scaled by --region-gain inside",
                  "X,Y,Z,R[,F]");
  flags.AddDouble("region-gain", &v->region_gain, "band gain inside --region, [0, 100]");
  flags.AddString("fade", &v->fade,
                  "lattice interpolant: quintic (Perlin 2002, C2 noise) | nonic (C4 noise: "
                  "integrators keep their order on curl noise) | cubic (Perlin 1985, C1 noise: "
                  "curl-noise velocity only C0)",
                  "KIND");
}

bool AnyFbmFlagSet(const FlagSet& flags) { return AnySet(flags, kFbmFlagNames); }

absl::Status BuildFbm(const FlagSet& flags, const FbmFlags& v, v1::FbmSpec* fbm) {
  if (flags.IsSet("octaves")) fbm->set_octaves(v.octaves);
  if (flags.IsSet("frequency")) fbm->set_frequency(v.frequency);
  if (flags.IsSet("lacunarity")) fbm->set_lacunarity(v.lacunarity);
  if (flags.IsSet("gain")) fbm->set_gain(v.gain);
  if (flags.IsSet("amplitude")) fbm->set_amplitude(v.amplitude);
  if (flags.IsSet("fade")) {
    if (v.fade == "quintic") {
      fbm->set_fade(v1::NOISE_FADE_QUINTIC);
    } else if (v.fade == "nonic") {
      fbm->set_fade(v1::NOISE_FADE_NONIC);
    } else if (v.fade == "cubic") {
      fbm->set_fade(v1::NOISE_FADE_CUBIC);
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat("--fade: unknown value '", v.fade, "'; expected quintic, nonic or cubic"));
    }
  }
  if (flags.IsSet("spectrum")) {
    if (v.spectrum == "gain") {
      fbm->set_spectrum(v1::SPECTRUM_GAIN);
    } else if (v.spectrum == "kolmogorov") {
      fbm->set_spectrum(v1::SPECTRUM_POWER_LAW);
      fbm->set_exponent(5.0 / 6.0);
    } else if (v.spectrum.rfind("power:", 0) == 0) {
      double p = 0;
      if (!absl::SimpleAtod(v.spectrum.substr(6), &p)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "--spectrum: '", v.spectrum, "' needs a number after power:, e.g. power:1.5"));
      }
      fbm->set_spectrum(v1::SPECTRUM_POWER_LAW);
      fbm->set_exponent(p);
    } else {
      return absl::InvalidArgumentError(absl::StrCat("--spectrum: unknown value '", v.spectrum,
                                                     "'; expected gain, kolmogorov or power:P"));
    }
  }
  if (flags.IsSet("band-weights")) {
    absl::StatusOr<std::vector<double>> w = ParseNumbers("band-weights", v.band_weights, 1, 12);
    if (!w.ok()) return w.status();
    for (double x : *w) fbm->add_band_weights(x);
  }
  if (flags.IsSet("region")) {
    absl::StatusOr<std::vector<double>> r = ParseNumbers("region", v.region, 4, 5);
    if (!r.ok()) return r.status();
    v1::TurbulenceRegion* region = fbm->mutable_region();
    SetVec3(region->mutable_center(), (*r)[0], (*r)[1], (*r)[2]);
    region->set_radius((*r)[3]);
    region->set_falloff(r->size() > 4 ? (*r)[4] : (*r)[3] / 2);
    region->set_enabled(true);
    region->set_gain_inside(v.region_gain);
  } else if (flags.IsSet("region-gain")) {
    return absl::InvalidArgumentError("--region-gain needs --region X,Y,Z,R");
  }
  return absl::OkStatus();
}

namespace {

// The curl-noise (and noise vector) term's flags, part of AddFieldFlags.
void AddCurlFlags(FlagSet& flags, CurlFlags* v) {
  flags.AddInt("seed", &v->seed, "noise seed; 0 = Perlin's reference permutation");
  flags.AddDouble("time-scale", &v->time_scale,
                  "seconds per noise time unit (the field evolves); 0 = steady", "SECONDS");
  AddFbmFlags(flags, &v->fbm);
  flags.AddList("sphere", &v->spheres, "spherical obstacle x,y,z,r (2D: x,y,r)", "X,Y,Z,R");
  flags.AddList("box", &v->boxes, "box obstacle x,y,z,hx,hy,hz (centre, half sizes; 2D: x,y,hx,hy)",
                "X,Y,Z,HX,HY,HZ");
  flags.AddList("plane", &v->planes,
                "half-space obstacle nx,ny,nz,offset (n.x = offset; 2D: nx,ny,offset)",
                "NX,NY,NZ,D");
  flags.AddDouble("influence", &v->influence, "obstacle influence distance d0, world units", "D");
}

bool AnyCurlFlagSet(const FlagSet& flags) {
  return AnyFbmFlagSet(flags) || AnySet(flags, kCurlOnlyFlagNames);
}

absl::Status BuildCurl(const FlagSet& flags, const CurlFlags& v, int dimension,
                       v1::CurlNoiseSpec* curl) {
  curl->set_seed(v.seed);
  curl->set_time_scale(v.time_scale);
  absl::Status fbm = BuildFbm(flags, v.fbm, curl->mutable_fbm());
  if (!fbm.ok()) return fbm;
  const bool two_d = dimension == 2;
  for (const std::string& text : v.spheres) {
    absl::StatusOr<std::vector<double>> s = ParseNumbers("sphere", text, two_d ? 3 : 4, 4);
    if (!s.ok()) return s.status();
    v1::Shape* shape = curl->mutable_obstacles()->add_shapes();
    shape->set_kind(v1::SHAPE_KIND_SPHERE);
    const bool short_form = s->size() == 3;
    SetVec3(shape->mutable_center(), (*s)[0], (*s)[1], short_form ? 0 : (*s)[2]);
    shape->set_radius(s->back());
  }
  for (const std::string& text : v.boxes) {
    absl::StatusOr<std::vector<double>> b = ParseNumbers("box", text, two_d ? 4 : 6, 6);
    if (!b.ok()) return b.status();
    if (b->size() == 5) {
      return absl::InvalidArgumentError(
          absl::StrCat("--box: expected 4 (2D) or 6 numbers, got '", text, "'"));
    }
    v1::Shape* shape = curl->mutable_obstacles()->add_shapes();
    shape->set_kind(v1::SHAPE_KIND_BOX);
    if (b->size() == 4) {
      SetVec3(shape->mutable_center(), (*b)[0], (*b)[1], 0);
      SetVec3(shape->mutable_half_extents(), (*b)[2], (*b)[3], 1);
    } else {
      SetVec3(shape->mutable_center(), (*b)[0], (*b)[1], (*b)[2]);
      SetVec3(shape->mutable_half_extents(), (*b)[3], (*b)[4], (*b)[5]);
    }
  }
  for (const std::string& text : v.planes) {
    absl::StatusOr<std::vector<double>> p = ParseNumbers("plane", text, two_d ? 3 : 4, 4);
    if (!p.ok()) return p.status();
    v1::Shape* shape = curl->mutable_obstacles()->add_shapes();
    shape->set_kind(v1::SHAPE_KIND_PLANE);
    if (p->size() == 3) {
      SetVec3(shape->mutable_normal(), (*p)[0], (*p)[1], 0);
    } else {
      SetVec3(shape->mutable_normal(), (*p)[0], (*p)[1], (*p)[2]);
    }
    shape->set_offset(p->back());
  }
  if (flags.IsSet("influence")) curl->mutable_obstacles()->set_influence(v.influence);
  return absl::OkStatus();
}

}  // namespace

void AddFieldFlags(FlagSet& flags, FieldFlags* v) {
  flags.AddString(
      "field", &v->kinds,
      "field terms, summed: curl, noise (the noise vector field: velocity = the noise "
      "channels, not divergence-free), uniform, rotation, vortex, plume (= curl + wind up)",
      "KIND[,KIND]", "server default: curl");
  flags.AddInt("dimension", &v->dimension, "2 or 3", "D");
  AddCurlFlags(flags, &v->curl);
  flags.AddString("wind", &v->wind, "uniform term's velocity, world units/s", "X,Y,Z",
                  "uniform 1,0,0; plume 0,0.5,0 (up = +y)");
  flags.AddString("center", &v->center, "rotation/vortex centre", "X,Y,Z");
  flags.AddString("axis", &v->axis, "rotation/vortex axis (2D: sign of z = sense)", "X,Y,Z");
  flags.AddDouble("angular-rate", &v->angular_rate, "rotation term's angular velocity, rad/s",
                  "RAD_PER_S");
  flags.AddDouble("circulation", &v->circulation, "vortex circulation, world units^2/s", "G");
  flags.AddDouble("core-radius", &v->core_radius, "vortex core radius, world units", "R");
}

bool AnyFieldFlagSet(const FlagSet& flags) {
  return flags.IsSet("dimension") || AnyCurlFlagSet(flags) || AnySet(flags, kAnalyticFlagNames);
}

absl::Status BuildField(const FlagSet& flags, const FieldFlags& v, v1::FieldSpec* field) {
  if (!AnyFieldFlagSet(flags)) return absl::OkStatus();
  const int dimension = v.dimension;
  if (flags.IsSet("dimension")) {
    if (dimension != 2 && dimension != 3) {
      return absl::InvalidArgumentError(
          absl::StrCat("--dimension must be 2 or 3, got ", dimension));
    }
    field->set_dimension(dimension);
  }
  // Only --dimension: the server's default curl term in that dimension.
  if (!AnyCurlFlagSet(flags) && !AnySet(flags, kAnalyticFlagNames)) return absl::OkStatus();

  // Curl noise and the noise vector field take the same noise flags.
  auto add_noise = [&](v1::FieldKind kind) -> absl::Status {
    v1::FieldTerm* term = field->add_terms();
    term->set_kind(kind);
    return BuildCurl(flags, v.curl, dimension, term->mutable_curl());
  };
  auto add_curl = [&]() { return add_noise(v1::FIELD_KIND_CURL_NOISE); };
  auto add_uniform = [&](const std::string& fallback) -> absl::Status {
    absl::StatusOr<v1::Vec3> wind = ParseVec3("wind", v.wind.empty() ? fallback : v.wind);
    if (!wind.ok()) return wind.status();
    v1::FieldTerm* term = field->add_terms();
    term->set_kind(v1::FIELD_KIND_UNIFORM);
    *term->mutable_velocity() = *wind;
    return absl::OkStatus();
  };
  auto add_rotating = [&](v1::FieldKind kind) -> absl::Status {
    absl::StatusOr<v1::Vec3> center = ParseVec3("center", v.center);
    if (!center.ok()) return center.status();
    absl::StatusOr<v1::Vec3> axis = ParseVec3("axis", v.axis);
    if (!axis.ok()) return axis.status();
    v1::FieldTerm* term = field->add_terms();
    term->set_kind(kind);
    *term->mutable_center() = *center;
    *term->mutable_axis() = *axis;
    if (kind == v1::FIELD_KIND_ROTATION) {
      term->set_rate(v.angular_rate);
    } else {
      term->set_circulation(v.circulation);
      term->set_core_radius(v.core_radius);
    }
    return absl::OkStatus();
  };

  for (absl::string_view kind : absl::StrSplit(v.kinds, ',', absl::SkipEmpty())) {
    absl::Status s;
    if (kind == "curl") {
      s = add_curl();
    } else if (kind == "noise" || kind == "noise-vector") {
      s = add_noise(v1::FIELD_KIND_NOISE_VECTOR);
    } else if (kind == "uniform") {
      s = add_uniform("1,0,0");
    } else if (kind == "rotation") {
      s = add_rotating(v1::FIELD_KIND_ROTATION);
    } else if (kind == "vortex") {
      s = add_rotating(v1::FIELD_KIND_POINT_VORTEX);
    } else if (kind == "plume") {
      s = add_curl();
      if (s.ok()) s = add_uniform("0,0.5,0");
    } else {
      return absl::InvalidArgumentError(absl::StrCat(
          "--field: unknown kind '", kind,
          "'; expected curl, noise, uniform, rotation, vortex or plume (comma-separated)"));
    }
    if (!s.ok()) return s;
  }
  if (field->terms().empty()) {
    return absl::InvalidArgumentError("--field needs at least one kind, e.g. --field curl");
  }
  return absl::OkStatus();
}

std::string DescribeField(const v1::FieldSpec& field) {
  std::string out = absl::StrCat(field.has_dimension() ? field.dimension() : 3, "D");
  if (field.terms().empty()) return out + " curl noise (server default)";
  for (int i = 0; i < field.terms_size(); ++i) {
    const v1::FieldTerm& t = field.terms(i);
    absl::StrAppend(&out, i == 0 ? " " : " + ");
    switch (t.kind()) {
      case v1::FIELD_KIND_CURL_NOISE:
      case v1::FIELD_KIND_NOISE_VECTOR: {
        const v1::FbmSpec& f = t.curl().fbm();
        absl::StrAppendFormat(&out, "%s (seed %d, %d octaves, f0 %g",
                              t.kind() == v1::FIELD_KIND_CURL_NOISE ? "curl noise" : "noise vector",
                              t.curl().seed(), f.has_octaves() ? f.octaves() : 4,
                              f.has_frequency() ? f.frequency() : 1.0);
        if (f.spectrum() == v1::SPECTRUM_POWER_LAW) {
          absl::StrAppendFormat(&out, ", f^-%.3g spectrum", f.exponent());
        }
        if (f.fade() == v1::NOISE_FADE_NONIC) absl::StrAppend(&out, ", nonic fade");
        if (f.fade() == v1::NOISE_FADE_CUBIC) absl::StrAppend(&out, ", cubic fade");
        if (t.curl().obstacles().shapes_size() > 0) {
          absl::StrAppend(&out, ", ", t.curl().obstacles().shapes_size(), " obstacles");
        }
        if (t.curl().time_scale() > 0) {
          absl::StrAppendFormat(&out, ", time scale %g s", t.curl().time_scale());
        }
        absl::StrAppend(&out, ")");
        break;
      }
      case v1::FIELD_KIND_UNIFORM:
        absl::StrAppend(&out, "uniform ", Vec3Text(t.velocity()));
        break;
      case v1::FIELD_KIND_ROTATION:
        absl::StrAppendFormat(&out, "rotation %g rad/s about %s", t.has_rate() ? t.rate() : 1.0,
                              Vec3Text(t.center()));
        break;
      case v1::FIELD_KIND_POINT_VORTEX:
        absl::StrAppendFormat(&out, "point vortex G=%g at %s",
                              t.has_circulation() ? t.circulation() : 1.0, Vec3Text(t.center()));
        break;
      default:
        absl::StrAppend(&out, FieldKindName(t.kind()));
    }
  }
  return out;
}

}  // namespace eddy::cli

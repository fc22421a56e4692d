#include "server/service/convert_types.h"

#include "absl/strings/str_cat.h"
#include "server/util/status.h"

namespace eddy::service {
namespace {

bool IsSet(const v1::Vec3& v) { return v.x() != 0 || v.y() != 0 || v.z() != 0; }

}  // namespace

std::array<double, 3> FromProto(const v1::Vec3& v) { return {v.x(), v.y(), v.z()}; }

void ToProto(const std::array<double, 3>& a, v1::Vec3* v) {
  v->set_x(a[0]);
  v->set_y(a[1]);
  v->set_z(a[2]);
}

absl::StatusOr<Integrator> IntegratorFromProto(int value, const std::string& name,
                                               Integrator unspecified) {
  return EnumFromProto(kIntegratorTable, value, name, unspecified);
}

v1::Integrator IntegratorToProto(Integrator integrator) {
  return EnumToProto(kIntegratorTable, integrator);
}

absl::StatusOr<FbmParams> FbmFromProto(const v1::FbmSpec& spec, const std::string& prefix) {
  FbmParams p;
  if (spec.has_octaves()) p.octaves = spec.octaves();
  if (spec.has_frequency()) p.frequency = spec.frequency();
  if (spec.has_lacunarity()) p.lacunarity = spec.lacunarity();
  EDDY_ASSIGN_OR_RETURN(
      p.spectrum, EnumFromProto(kSpectrumTable, spec.spectrum(), prefix + "spectrum", p.spectrum));
  EDDY_ASSIGN_OR_RETURN(p.fade,
                        EnumFromProto(kNoiseFadeTable, spec.fade(), prefix + "fade", p.fade));
  if (spec.has_gain()) p.gain = spec.gain();
  if (spec.has_exponent()) p.exponent = spec.exponent();
  if (spec.has_amplitude()) p.amplitude = spec.amplitude();
  p.band_weights.assign(spec.band_weights().begin(), spec.band_weights().end());
  const v1::TurbulenceRegion& r = spec.region();
  p.region.enabled = r.enabled();
  if (r.enabled()) {
    p.region.center = FromProto(r.center());
    p.region.radius = r.radius();
    p.region.falloff = r.falloff();
    p.region.band_gain.assign(r.band_gain().begin(), r.band_gain().end());
    if (r.has_gain_inside()) p.region.gain_inside = r.gain_inside();
  }
  EDDY_RETURN_IF_ERROR(ValidateFbmParams(p, prefix));
  return p;
}

absl::StatusOr<CurlNoiseParams> CurlNoiseFromProto(const v1::CurlNoiseSpec& spec, int dimension,
                                                   const std::string& prefix) {
  CurlNoiseParams c;
  c.seed = spec.seed();
  EDDY_ASSIGN_OR_RETURN(c.fbm, FbmFromProto(spec.fbm(), prefix + "fbm."));
  c.time_scale = spec.time_scale();
  if (spec.obstacles().has_influence()) c.obstacles.influence = spec.obstacles().influence();
  for (int i = 0; i < spec.obstacles().shapes_size(); ++i) {
    const v1::Shape& s = spec.obstacles().shapes(i);
    Shape shape;
    EDDY_ASSIGN_OR_RETURN(
        shape.kind,
        EnumFromProto(kShapeKindTable, s.kind(),
                      absl::StrCat(prefix, "obstacles.shapes[", i, "].kind"), std::nullopt));
    shape.center = FromProto(s.center());
    shape.radius = s.radius();
    shape.half_extents = FromProto(s.half_extents());
    shape.normal = FromProto(s.normal());
    shape.offset = s.offset();
    c.obstacles.shapes.push_back(shape);
  }
  EDDY_RETURN_IF_ERROR(ValidateCurlNoiseParams(c, dimension, prefix));
  return c;
}

absl::StatusOr<FieldParams> FieldFromProto(const v1::FieldSpec& spec, const std::string& prefix) {
  const int dimension = spec.has_dimension() ? spec.dimension() : FieldParams().dimension;
  EDDY_RETURN_IF_ERROR(CheckIntRange(prefix + "dimension", dimension, 2, 3));
  if (spec.terms_size() > kMaxFieldTerms) {
    return absl::InvalidArgumentError(absl::StrCat(prefix, "terms has ", spec.terms_size(),
                                                   " entries; at most ", kMaxFieldTerms,
                                                   " are allowed"));
  }
  if (spec.terms_size() == 0) return DefaultFieldParams(dimension);
  FieldParams p;
  p.dimension = dimension;
  for (int i = 0; i < spec.terms_size(); ++i) {
    const v1::FieldTerm& t = spec.terms(i);
    const std::string tp = absl::StrCat(prefix, "terms[", i, "].");
    FieldTerm term;
    EDDY_ASSIGN_OR_RETURN(term.kind,
                          EnumFromProto(kFieldKindTable, t.kind(), tp + "kind", std::nullopt));
    if (HasNoiseParams(term.kind)) {
      EDDY_ASSIGN_OR_RETURN(term.curl, CurlNoiseFromProto(t.curl(), p.dimension, tp + "curl."));
    }
    term.velocity = FromProto(t.velocity());
    term.center = FromProto(t.center());
    if (IsSet(t.axis())) term.axis = FromProto(t.axis());
    if (t.has_rate()) term.rate = t.rate();
    if (t.has_circulation()) term.circulation = t.circulation();
    if (t.has_core_radius()) term.core_radius = t.core_radius();
    p.terms.push_back(term);
  }
  EDDY_RETURN_IF_ERROR(ValidateFieldParams(p, prefix));
  return p;
}

void ToProto(const FieldParams& params, v1::FieldSpec* spec) {
  spec->Clear();
  spec->set_dimension(params.dimension);
  for (const FieldTerm& t : params.terms) {
    v1::FieldTerm* out = spec->add_terms();
    out->set_kind(EnumToProto(kFieldKindTable, t.kind));
    switch (t.kind) {
      case FieldKind::kCurlNoise:
      case FieldKind::kNoiseVector: {
        v1::CurlNoiseSpec* c = out->mutable_curl();
        c->set_seed(t.curl.seed);
        c->set_time_scale(t.curl.time_scale);
        v1::FbmSpec* f = c->mutable_fbm();
        const FbmParams& fp = t.curl.fbm;
        f->set_octaves(fp.octaves);
        f->set_frequency(fp.frequency);
        f->set_lacunarity(fp.lacunarity);
        f->set_spectrum(EnumToProto(kSpectrumTable, fp.spectrum));
        f->set_gain(fp.gain);
        f->set_exponent(fp.exponent);
        f->set_amplitude(fp.amplitude);
        f->set_fade(EnumToProto(kNoiseFadeTable, fp.fade));
        for (double w : fp.band_weights) f->add_band_weights(w);
        if (fp.region.enabled) {
          v1::TurbulenceRegion* r = f->mutable_region();
          r->set_enabled(true);
          ToProto(fp.region.center, r->mutable_center());
          r->set_radius(fp.region.radius);
          r->set_falloff(fp.region.falloff);
          for (double g : fp.region.band_gain) r->add_band_gain(g);
          r->set_gain_inside(fp.region.gain_inside);
        }
        v1::Obstacles* o = c->mutable_obstacles();
        o->set_influence(t.curl.obstacles.influence);
        for (const Shape& s : t.curl.obstacles.shapes) {
          v1::Shape* so = o->add_shapes();
          so->set_kind(EnumToProto(kShapeKindTable, s.kind));
          ToProto(s.center, so->mutable_center());
          so->set_radius(s.radius);
          ToProto(s.half_extents, so->mutable_half_extents());
          ToProto(s.normal, so->mutable_normal());
          so->set_offset(s.offset);
        }
        break;
      }
      case FieldKind::kUniform:
        ToProto(t.velocity, out->mutable_velocity());
        break;
      case FieldKind::kRotation:
        ToProto(t.center, out->mutable_center());
        ToProto(t.axis, out->mutable_axis());
        out->set_rate(t.rate);
        break;
      case FieldKind::kPointVortex:
        ToProto(t.center, out->mutable_center());
        ToProto(t.axis, out->mutable_axis());
        out->set_circulation(t.circulation);
        out->set_core_radius(t.core_radius);
        break;
    }
  }
}

}  // namespace eddy::service

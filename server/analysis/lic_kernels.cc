// The Highway kernels of lic_kernels.h. foreach_target.h compiles this
// file once per target (the same HWY_TARGETS as the field kernels:
// server/CMakeLists.txt); HWY_DYNAMIC_DISPATCH runs the one simd.h chose.
//
// Bit-identity across targets: Mul then Add, never MulAdd (and the file is
// compiled with -ffp-contract=off); the operations of lic_kernels.h's
// formulas in their order; indices by exact integer work. Clamping by
// Min(Max(·)) equals std::clamp here: the values are never NaN (positions
// and directions stay finite) and never −0 (x − ½ is −0 for no x).

#include "server/analysis/lic_kernels.h"

#include <cstdint>
#include <limits>

// clang-format off
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "server/analysis/lic_kernels.cc"
#include "hwy/foreach_target.h"  // IWYU pragma: keep
#include "hwy/highway.h"
// clang-format on

HWY_BEFORE_NAMESPACE();
namespace eddy {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using D = hn::ScalableTag<double>;
using V = hn::Vec<D>;
using M = hn::Mask<D>;
// Grid indices: 32-bit lanes, as many as D has (width · height · 2 <
// 2^31 for sides up to 4096).
using DI = hn::Rebind<int32_t, D>;
using VI = hn::Vec<DI>;
using DF = hn::Rebind<float, D>;

static_assert(hn::MaxLanes(D()) <= kLicBlock, "a vector of doubles outgrows kLicBlock");

// The four pixel centres around (x, y), as indices of their first channel,
// and the weights between them (lic_kernels.h).
struct Cell {
  VI i00, i10, i01, i11;
  V fx, fy;
};

HWY_INLINE Cell CellAt(V x, V y, const LicGrid& grid, int channels) {
  const D d;
  const DI di;
  const V half = hn::Set(d, 0.5);
  const V cx = hn::Min(hn::Max(hn::Sub(x, half), hn::Zero(d)), hn::Set(d, grid.width - 1));
  const V cy = hn::Min(hn::Max(hn::Sub(y, half), hn::Zero(d)), hn::Set(d, grid.height - 1));
  const VI i0 = hn::DemoteTo(di, cx);
  const VI j0 = hn::DemoteTo(di, cy);
  const VI one = hn::Set(di, 1);
  const VI i1 = hn::Min(hn::Add(i0, one), hn::Set(di, grid.width - 1));
  const VI j1 = hn::Min(hn::Add(j0, one), hn::Set(di, grid.height - 1));
  const VI width = hn::Set(di, grid.width);
  const VI stride = hn::Set(di, channels);
  const VI row0 = hn::Mul(j0, width);
  const VI row1 = hn::Mul(j1, width);
  Cell c;
  c.i00 = hn::Mul(hn::Add(row0, i0), stride);
  c.i10 = hn::Mul(hn::Add(row0, i1), stride);
  c.i01 = hn::Mul(hn::Add(row1, i0), stride);
  c.i11 = hn::Mul(hn::Add(row1, i1), stride);
  c.fx = hn::Sub(cx, hn::PromoteTo(d, i0));
  c.fy = hn::Sub(cy, hn::PromoteTo(d, j0));
  return c;
}

// The bilinear value at the cell of the channel that starts at `values`.
HWY_INLINE V Bilinear(const Cell& c, const float* HWY_RESTRICT values) {
  const D d;
  const DF df;
  const V a00 = hn::PromoteTo(d, hn::GatherIndex(df, values, c.i00));
  const V a10 = hn::PromoteTo(d, hn::GatherIndex(df, values, c.i10));
  const V a01 = hn::PromoteTo(d, hn::GatherIndex(df, values, c.i01));
  const V a11 = hn::PromoteTo(d, hn::GatherIndex(df, values, c.i11));
  const V top = hn::Add(a00, hn::Mul(c.fx, hn::Sub(a10, a00)));
  const V bottom = hn::Add(a01, hn::Mul(c.fx, hn::Sub(a11, a01)));
  return hn::Add(top, hn::Mul(c.fy, hn::Sub(bottom, top)));
}

// k[stage] and live for the lanes at offset i, from the velocities q.
HWY_INLINE void StoreDirection(V qx, V qy, V sign, int stage, size_t i, LicLanes* s) {
  const D d;
  const V n = hn::Sqrt(hn::Add(hn::Mul(qx, qx), hn::Mul(qy, qy)));
  const M found = hn::And(hn::Gt(n, hn::Zero(d)),
                          hn::Lt(n, hn::Set(d, std::numeric_limits<double>::infinity())));
  hn::StoreU(hn::IfThenElseZero(found, hn::Mul(hn::Div(qx, n), sign)), d, s->kx[stage] + i);
  hn::StoreU(hn::IfThenElseZero(found, hn::Mul(hn::Div(qy, n), sign)), d, s->ky[stage] + i);
  const V live = hn::LoadU(d, s->live + i);
  hn::StoreU(hn::IfThenElseZero(found, live), d, s->live + i);
}

void Directions(const double* qx, const double* qy, int stage, double sign, LicLanes* s) {
  const D d;
  const V vsign = hn::Set(d, sign);
  for (size_t i = 0; i < s->n; i += hn::Lanes(d)) {
    StoreDirection(hn::LoadU(d, qx + i), hn::LoadU(d, qy + i), vsign, stage, i, s);
  }
}

void SampledStage(const LicGrid& velocity, int stage, double c, double sign, LicLanes* s) {
  const D d;
  const V vsign = hn::Set(d, sign);
  const V vc = hn::Set(d, c);
  for (size_t i = 0; i < s->n; i += hn::Lanes(d)) {
    V x = hn::LoadU(d, s->px + i);
    V y = hn::LoadU(d, s->py + i);
    if (stage > 0) {
      x = hn::Add(x, hn::Mul(vc, hn::LoadU(d, s->kx[stage - 1] + i)));
      y = hn::Add(y, hn::Mul(vc, hn::LoadU(d, s->ky[stage - 1] + i)));
    }
    const Cell cell = CellAt(x, y, velocity, 2);
    StoreDirection(Bilinear(cell, velocity.values), Bilinear(cell, velocity.values + 1), vsign,
                   stage, i, s);
  }
}

// p + (h / 6) · (((k1 + 2 k2) + 2 k3) + k4) for one axis.
HWY_INLINE V Rk4(V p, V h6, const double* const* k, size_t i) {
  const D d;
  const V two = hn::Set(d, 2.0);
  V t = hn::Add(hn::LoadU(d, k[0] + i), hn::Mul(two, hn::LoadU(d, k[1] + i)));
  t = hn::Add(t, hn::Mul(two, hn::LoadU(d, k[2] + i)));
  t = hn::Add(t, hn::LoadU(d, k[3] + i));
  return hn::Add(p, hn::Mul(h6, t));
}

void Advance(const LicGrid& noise, bool rk4, double h, double kernel_weight, LicLanes* s) {
  const D d;
  const V vh = hn::Set(d, h);
  const V h6 = hn::Set(d, h / 6);
  const V zero = hn::Zero(d);
  const V width = hn::Set(d, noise.width);
  const V height = hn::Set(d, noise.height);
  const V wk = hn::Set(d, kernel_weight);
  for (size_t i = 0; i < s->n; i += hn::Lanes(d)) {
    V x = hn::LoadU(d, s->px + i);
    V y = hn::LoadU(d, s->py + i);
    if (rk4) {
      x = Rk4(x, h6, s->kx, i);
      y = Rk4(y, h6, s->ky, i);
    } else {
      x = hn::Add(x, hn::Mul(vh, hn::LoadU(d, s->kx[1] + i)));
      y = hn::Add(y, hn::Mul(vh, hn::LoadU(d, s->ky[1] + i)));
    }
    const M inside = hn::And(hn::And(hn::Ge(x, zero), hn::Le(x, width)),
                             hn::And(hn::Ge(y, zero), hn::Le(y, height)));
    const M live = hn::And(inside, hn::Ne(hn::LoadU(d, s->live + i), zero));
    const V sample = Bilinear(CellAt(x, y, noise, 1), noise.values);
    const V sum = hn::LoadU(d, s->sum + i);
    const V weight = hn::LoadU(d, s->weight + i);
    hn::StoreU(x, d, s->px + i);
    hn::StoreU(y, d, s->py + i);
    hn::StoreU(hn::IfThenElse(live, hn::Add(sum, hn::Mul(wk, sample)), sum), d, s->sum + i);
    hn::StoreU(hn::IfThenElse(live, hn::Add(weight, wk), weight), d, s->weight + i);
    hn::StoreU(hn::IfThenElseZero(live, hn::Set(d, 1.0)), d, s->live + i);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace eddy
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace eddy {

HWY_EXPORT(Directions);
HWY_EXPORT(SampledStage);
HWY_EXPORT(Advance);

void LicDirections(const double* qx, const double* qy, int stage, double sign, LicLanes* lanes) {
  HWY_DYNAMIC_DISPATCH(Directions)(qx, qy, stage, sign, lanes);
}

void LicSampledStage(const LicGrid& velocity, int stage, double c, double sign, LicLanes* lanes) {
  HWY_DYNAMIC_DISPATCH(SampledStage)(velocity, stage, c, sign, lanes);
}

void LicAdvance(const LicGrid& noise, bool rk4, double h, double kernel_weight, LicLanes* lanes) {
  HWY_DYNAMIC_DISPATCH(Advance)(noise, rk4, h, kernel_weight, lanes);
}

}  // namespace eddy
#endif  // HWY_ONCE

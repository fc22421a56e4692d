// The Highway kernels of fbm_kernels.h. foreach_target.h compiles this file
// once per target (HWY_TARGETS: AVX-512, AVX2, SSE4 and the EMU128 scalar
// fallback); HWY_DYNAMIC_DISPATCH runs the one simd.h chose.
//
// Bit-identity across targets rests on three rules, kept throughout:
//   - Mul then Add, never MulAdd (and the file is compiled with
//     -ffp-contract=off, so the compiler fuses nothing either);
//   - the operations of the scalar kernels (noise_kernels.h, fbm.h), in their
//     order: lerps along x, then y, z and w; the product rule as there;
//   - exact integer work (floors, cells, hashes, gradient vectors), so
//     gathers, byte permutes and lane selections are not a source of
//     difference.
//
// The permutation is looked up by gathers of Permutation::pairs(), except on
// AVX3_DL (AVX-512 with VBMI: Ice Lake and later), whose float kernels look
// it up by byte permutes of Permutation::bytes() (ByteLookup below).

#include "server/field/fbm_kernels.h"

#include <cstdint>
#include <limits>
#include <type_traits>

#ifndef EDDY_SERVER_FIELD_FBM_KERNELS_ARGS_
#define EDDY_SERVER_FIELD_FBM_KERNELS_ARGS_
namespace eddy {
namespace fbm_kernels_internal {

// The kernel's arguments, as FbmGradientBlock's; one type for every target
// (outside HWY_NAMESPACE), since one dispatch table holds them all.
template <typename T>
struct Args {
  const FbmBands<T>* bands;
  const int32_t* const* pairs;  // Permutation::pairs() of each channel
  const uint8_t* const* bytes;  // Permutation::bytes() of each channel
  int channels, dims;
  bool has_time;
  T time_coord;
  FbmBlock<T>* block;
  FbmBlock2<T>* block2;  // the same block, for second derivatives; else null
  bool skip_own_axis;    // channel c's derivative along axis c is not needed
};

// Grad4 (noise.h) as a table: component k of hash h (0..31) is 0 when
// k = h >> 3, else -1 or 1 by the next of h's bits 0, 1, 2 in axis order.
template <typename T>
struct Grad4Table {
  T g[4][32];
};
template <typename T>
constexpr Grad4Table<T> MakeGrad4Table() {
  Grad4Table<T> t{};
  for (int h = 0; h < 32; ++h) {
    int bit = 0;
    for (int k = 0; k < 4; ++k) {
      if (k == (h >> 3)) {
        t.g[k][h] = T(0);
      } else {
        t.g[k][h] = ((h >> bit) & 1) ? T(-1) : T(1);
        ++bit;
      }
    }
  }
  return t;
}
template <typename T>
inline constexpr Grad4Table<T> kGrad4 = MakeGrad4Table<T>();

}  // namespace fbm_kernels_internal
}  // namespace eddy
#endif  // EDDY_SERVER_FIELD_FBM_KERNELS_ARGS_

// clang-format off
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "server/field/fbm_kernels.cc"
#include "hwy/foreach_target.h"  // IWYU pragma: keep
#include "hwy/highway.h"
// clang-format on

HWY_BEFORE_NAMESPACE();
namespace eddy {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
using fbm_kernels_internal::Args;

template <class D>
using V = hn::VFromD<D>;
// Lattice indices: 32-bit lanes, as many as D has (half a vector for
// doubles).
template <class D>
using IndexTag = hn::Rebind<int32_t, D>;
template <class D>
using VI = hn::VFromD<IndexTag<D>>;

template <class D>
HWY_INLINE V<D> ToReal(D d, VI<D> v) {
  if constexpr (sizeof(hn::TFromD<D>) == 4) {
    return hn::ConvertTo(d, v);
  } else {
    return hn::PromoteTo(d, v);
  }
}

// Truncation to int32. REQUIRES: |v| < 2^31.
template <class D>
HWY_INLINE VI<D> ToIndex(D d, V<D> v) {
  const IndexTag<D> di;
  if constexpr (sizeof(hn::TFromD<D>) == 4) {
    (void)d;
    return hn::ConvertTo(di, v);
  } else {
    return hn::DemoteTo(di, v);
  }
}

// std::floor bit for bit. Highway's portable Floor returns +0 for -0;
// floor(x) always has the sign of x, so the sign is copied back.
template <class Vec>
HWY_INLINE Vec ExactFloor(Vec v) {
#if HWY_TARGET == HWY_EMU128 || HWY_TARGET == HWY_SCALAR
  return hn::CopySign(hn::Floor(v), v);
#else
  return hn::Floor(v);
#endif
}

// One noise axis of a band: noise.h's Cell and the fade weights.
template <class D>
struct Axis {
  VI<D> cell;        // floor(q) mod 256
  V<D> frac, frac1;  // q - floor(q), and that minus 1
  V<D> fade, dfade;  // Fade(frac), DFade(frac)
  V<D> ddfade;       // DDFade(frac), with second derivatives only
};

template <int kOrder, class D>
HWY_INLINE Axis<D> SetAxis(D d, V<D> q, NoiseFade fade) {
  using T = hn::TFromD<D>;
  const IndexTag<D> di;
  Axis<D> a;
  const V<D> f = ExactFloor(q);
  a.frac = hn::Sub(q, f);
  a.frac1 = hn::Sub(a.frac, hn::Set(d, T(1)));
  V<D> wrapped;
  if constexpr (sizeof(T) == 4) {
    // Floats of magnitude >= 2^31 are multiples of 256: cell 0, as for NaN.
    wrapped = hn::IfThenElseZero(hn::Lt(hn::Abs(f), hn::Set(d, T(2147483648.0))), f);
  } else {
    // f mod 256, exactly: f / 256, its floor and the product by 256 are
    // exact, and so is the difference (less than 256, a multiple of f's
    // ulp). Infinities and NaN give 0.
    const V<D> m =
        hn::Sub(f, hn::Mul(ExactFloor(hn::Mul(f, hn::Set(d, T(1.0 / 256)))), hn::Set(d, T(256))));
    wrapped =
        hn::IfThenElseZero(hn::Lt(hn::Abs(f), hn::Set(d, std::numeric_limits<T>::infinity())), m);
  }
  a.cell = hn::And(ToIndex(d, wrapped), hn::Set(di, 255));
  const V<D> t = a.frac;
  const V<D> one = hn::Set(d, T(1));
  if (fade == NoiseFade::kCubic) {
    // CubicFade, DCubicFade and DDCubicFade (fade.h), operation for
    // operation: (t t)(3 - 2t), (6t)(1 - t), 6 - 12t.
    a.fade = hn::Mul(hn::Mul(t, t), hn::Sub(hn::Set(d, T(3)), hn::Mul(hn::Set(d, T(2)), t)));
    a.dfade = hn::Mul(hn::Mul(hn::Set(d, T(6)), t), hn::Sub(one, t));
    if constexpr (kOrder == 2) {
      a.ddfade = hn::Sub(hn::Set(d, T(6)), hn::Mul(hn::Set(d, T(12)), t));
    }
  } else if (fade == NoiseFade::kNonic) {
    // NonicFade and DNonicFade (fade.h), operation for operation.
    V<D> poly = hn::Add(hn::Set(d, T(-315)), hn::Mul(t, hn::Set(d, T(70))));
    poly = hn::Add(hn::Set(d, T(540)), hn::Mul(t, poly));
    poly = hn::Add(hn::Set(d, T(-420)), hn::Mul(t, poly));
    poly = hn::Add(hn::Set(d, T(126)), hn::Mul(t, poly));
    const V<D> t5 = hn::Mul(hn::Mul(hn::Mul(hn::Mul(t, t), t), t), t);
    a.fade = hn::Mul(t5, poly);
    const V<D> am = hn::Mul(t, hn::Sub(one, t));
    a.dfade = hn::Mul(hn::Mul(hn::Mul(hn::Mul(hn::Set(d, T(630)), am), am), am), am);
    if constexpr (kOrder == 2) {
      // DDNonicFade: 2520 a^3 (1 - 2t).
      a.ddfade = hn::Mul(hn::Mul(hn::Mul(hn::Mul(hn::Set(d, T(2520)), am), am), am),
                         hn::Sub(one, hn::Mul(hn::Set(d, T(2)), t)));
    }
  } else {
    // QuinticFade and DQuinticFade.
    const V<D> inner = hn::Add(hn::Mul(t, hn::Sub(hn::Mul(t, hn::Set(d, T(6))), hn::Set(d, T(15)))),
                               hn::Set(d, T(10)));
    a.fade = hn::Mul(hn::Mul(hn::Mul(t, t), t), inner);
    a.dfade = hn::Mul(hn::Mul(hn::Mul(hn::Set(d, T(30)), t), t),
                      hn::Add(hn::Mul(t, hn::Sub(t, hn::Set(d, T(2)))), one));
    if constexpr (kOrder == 2) {
      // DDQuinticFade: 60 t (2t^2 - 3t + 1).
      const V<D> quad = hn::Add(
          hn::Sub(hn::Mul(hn::Mul(hn::Set(d, T(2)), t), t), hn::Mul(hn::Set(d, T(3)), t)), one);
      a.ddfade = hn::Mul(hn::Mul(hn::Set(d, T(60)), t), quad);
    }
  }
  return a;
}

// A noise value and its gradient along the (up to three) spatial axes.
// With second derivatives also its Hessian, h[kHessianSlot[a][b]].
template <class D>
struct ValueGrad {
  V<D> v, g[3], h[6];
};

// Lerp of two corners (or partial lerps) with weight t along kAxis:
// a + t (b - a) for the value and each of the kGrads gradient components,
// plus the derivative of the weight, dt (b - a), on component kAxis when it
// is spatial (kAxis < kGrads). noise_kernels.h's Noise3Lerps, term for term.
// With kOrder = 2 the Hessian too, by the product rule once more:
//   h_ij = a_ij + t (b_ij - a_ij) + [i = kAxis] dt D_j + [j = kAxis] dt D_i
//          + [i = j = kAxis] ddt (b - a),   D_k = b.g[k] - a.g[k],
// with the two dt terms of h_kk summed as (dt + dt) D_k. Gradient component
// kSkip (if >= 0, first order only) is not computed.
template <int kAxis, int kGrads, int kOrder, int kSkip = -1, class D>
HWY_INLINE ValueGrad<D> Lerp(const ValueGrad<D>& a, const ValueGrad<D>& b, V<D> t, V<D> dt,
                             V<D> ddt) {
  ValueGrad<D> r = a;  // components k >= kGrads are not used
  const V<D> diff = hn::Sub(b.v, a.v);
  r.v = hn::Add(a.v, hn::Mul(t, diff));
  V<D> dg[3];
  for (int k = 0; k < kGrads; ++k) {
    if (k == kSkip) continue;
    dg[k] = hn::Sub(b.g[k], a.g[k]);
    r.g[k] = hn::Add(a.g[k], hn::Mul(t, dg[k]));
    if (k == kAxis) r.g[k] = hn::Add(r.g[k], hn::Mul(dt, diff));
  }
  if constexpr (kOrder == 2) {
    for (int i = 0; i < kGrads; ++i) {
      for (int j = i; j < kGrads; ++j) {
        const int slot = kHessianSlot[i][j];
        V<D> h = hn::Add(a.h[slot], hn::Mul(t, hn::Sub(b.h[slot], a.h[slot])));
        if (i == kAxis && j == kAxis) {
          h = hn::Add(h, hn::Mul(hn::Add(dt, dt), dg[i]));
          h = hn::Add(h, hn::Mul(ddt, diff));
        } else if (i == kAxis) {
          h = hn::Add(h, hn::Mul(dt, dg[j]));
        } else if (j == kAxis) {
          h = hn::Add(h, hn::Mul(dt, dg[i]));
        }
        r.h[slot] = h;
      }
    }
  }
  return r;
}

// A corner's Hessian is zero (its value is linear in the position).
template <int kOrder, class D>
HWY_INLINE void ZeroHessian(D d, ValueGrad<D>* c) {
  if constexpr (kOrder == 2) {
    for (int k = 0; k < 6; ++k) c->h[k] = hn::Zero(d);
  }
}

#undef EDDY_BYTE_HASH  // defined once per target
#if HWY_TARGET == HWY_AVX3_DL
#define EDDY_BYTE_HASH 1
#else
#define EDDY_BYTE_HASH 0
#endif

// Whether D's lattice hashes come from byte permutes (AVX3_DL vectors of 16
// floats or 8 doubles: 16 or 8 lanes of hashes) instead of gathers.
//
// Byte permutes work on hashes packed four to a 32-bit lane: byte m of lane
// j is the m-th hash of point j. vpermi2b looks 64 bytes up at once in
// 128-byte tables, so one lookup of p[0..255] (two permutes and a blend)
// does four hashes of 16 points, where a gather does one (or a pair). A 3D
// cell takes 4 such lookups instead of 7 gathers, a 4D cell 8 instead of 15.
template <class D>
constexpr bool kByteHash = EDDY_BYTE_HASH && hn::MaxLanes(D()) * sizeof(hn::TFromD<D>) == 64;

#if EDDY_BYTE_HASH
// A lane vector of hashes as a 512-bit register (8 lanes: the upper half
// undefined, and ignored), and back.
template <class D>
HWY_INLINE __m512i Wide(VI<D> v) {
  if constexpr (sizeof(v.raw) == 64) {
    return v.raw;
  } else {
    return _mm512_castsi256_si512(v.raw);
  }
}
template <class D>
HWY_INLINE VI<D> Narrow(__m512i v) {
  if constexpr (sizeof(VI<D>) == 64) {
    return VI<D>{v};
  } else {
    return VI<D>{_mm512_castsi512_si256(v)};
  }
}
#endif

// p[idx] for every byte of idx: bits 0-6 pick an entry of a 128-byte half,
// bit 7 the half. REQUIRES: kByteHash<D>; p holds the 256 entries.
template <class D>
HWY_INLINE VI<D> ByteLookup(D, const uint8_t* p, VI<D> idx) {
#if EDDY_BYTE_HASH
  if constexpr (kByteHash<D>) {
    const __m512i i = Wide<D>(idx);
    const __m512i lo =
        _mm512_permutex2var_epi8(_mm512_loadu_si512(p), i, _mm512_loadu_si512(p + 64));
    const __m512i hi =
        _mm512_permutex2var_epi8(_mm512_loadu_si512(p + 128), i, _mm512_loadu_si512(p + 192));
    return Narrow<D>(_mm512_mask_blend_epi8(_mm512_movepi8_mask(i), lo, hi));
  }
#endif
  (void)p;
  return idx;
}

// Byte-wise sum (mod 256 in every byte). REQUIRES: kByteHash<D>.
template <class D>
HWY_INLINE VI<D> AddBytes(D, VI<D> a, VI<D> b) {
#if EDDY_BYTE_HASH
  if constexpr (kByteHash<D>) return Narrow<D>(_mm512_add_epi8(Wide<D>(a), Wide<D>(b)));
#endif
  (void)b;
  return a;
}

// The cells of a band's axes for byte lookups, each cell byte in all four
// bytes of its lane, plus the offsets every level adds:
//   x01 = [X, X+1, X, X+1], y0011 = [Y, Y, Y+1, Y+1], z = [Z]*4, w = [W]*4.
template <class D>
struct ByteCells {
  VI<D> x01, y0011, z, w;
};

template <int kAxes, class D>
HWY_INLINE ByteCells<D> MakeByteCells(D d, const Axis<D>* axes) {
  ByteCells<D> c{};
#if EDDY_BYTE_HASH
  if constexpr (kByteHash<D>) {
    const __m512i spread = _mm512_set4_epi32(0x0C0C0C0C, 0x08080808, 0x04040404, 0);
    auto cell = [&](int k) { return Narrow<D>(_mm512_shuffle_epi8(Wide<D>(axes[k].cell), spread)); };
    const IndexTag<D> di;
    c.x01 = AddBytes(d, cell(0), hn::Set(di, 0x01000100));
    c.y0011 = AddBytes(d, cell(1), hn::Set(di, 0x01010000));
    if constexpr (kAxes >= 3) c.z = cell(2);
    if constexpr (kAxes >= 4) c.w = cell(3);
  }
#endif
  (void)d;
  (void)axes;
  return c;
}

// Hash m (0..3) of a lane of packed hashes, in the low bits (the gradient
// rules mask what they use).
template <class D>
HWY_INLINE VI<D> PackedHash(VI<D> packed, int m) {
  return hn::ShiftRightSame(packed, 8 * m);
}

// Gather of pairs()[index]: p[index] in the low byte, p[index + 1] above.
template <class D>
HWY_INLINE VI<D> Pair(D, const int32_t* pairs, VI<D> index) {
  return hn::GatherIndex(IndexTag<D>(), pairs, index);
}
template <class D>
HWY_INLINE VI<D> Low(D, VI<D> pair) {
  return hn::And(pair, hn::Set(IndexTag<D>(), 255));
}
template <class D>
HWY_INLINE VI<D> High(D, VI<D> pair) {
  return hn::ShiftRight<8>(pair);
}

// Grad3Table (noise_kernels.h) at hashes h & 15 as reals: one permute per
// component where a vector holds the 16 entries (AVX-512 floats) or a
// two-table permute does (AVX-512 doubles), two and a blend where a vector
// holds 8 (AVX2 floats), else noise.h's Grad3 rule computed on integers
// (the same ±1/0 values). simd.cc allows x86 targets only, so 16 float or
// 8 double lanes mean AVX-512.
template <class D>
HWY_INLINE void Grad3(D d, VI<D> h, V<D>* gx, V<D>* gy, V<D>* gz) {
  using T = hn::TFromD<D>;
  const IndexTag<D> di;
  h = hn::And(h, hn::Set(di, 15));
  using G = noise_internal::Grad3Table<T>;
  constexpr size_t kLanes = hn::MaxLanes(D());
  if constexpr (sizeof(T) == 4 && kLanes == 16) {
    const auto idx = hn::IndicesFromVec(d, h);
    *gx = hn::TableLookupLanes(hn::LoadU(d, G::kX), idx);
    *gy = hn::TableLookupLanes(hn::LoadU(d, G::kY), idx);
    *gz = hn::TableLookupLanes(hn::LoadU(d, G::kZ), idx);
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
  } else if constexpr (sizeof(T) == 8 && kLanes == 8) {
    // AVX-512 doubles (the only 8-lane doubles): 64-bit indices, one
    // two-table permute (vpermi2pd) per component.
    const auto h64 = hn::PromoteTo(hn::Rebind<int64_t, D>(), h);
    auto lookup = [&](const T* table) {
      return V<D>{_mm512_permutex2var_pd(hn::LoadU(d, table).raw, h64.raw,
                                         hn::LoadU(d, table + 8).raw)};
    };
    *gx = lookup(G::kX);
    *gy = lookup(G::kY);
    *gz = lookup(G::kZ);
#endif
  } else if constexpr (sizeof(T) == 4 && kLanes == 8) {
    const auto idx = hn::IndicesFromVec(d, hn::And(h, hn::Set(di, 7)));
    const auto upper = hn::RebindMask(d, hn::Gt(h, hn::Set(di, 7)));
    *gx = hn::IfThenElse(upper, hn::TableLookupLanes(hn::LoadU(d, G::kX + 8), idx),
                         hn::TableLookupLanes(hn::LoadU(d, G::kX), idx));
    *gy = hn::IfThenElse(upper, hn::TableLookupLanes(hn::LoadU(d, G::kY + 8), idx),
                         hn::TableLookupLanes(hn::LoadU(d, G::kY), idx));
    *gz = hn::IfThenElse(upper, hn::TableLookupLanes(hn::LoadU(d, G::kZ + 8), idx),
                         hn::TableLookupLanes(hn::LoadU(d, G::kZ), idx));
  } else {
    // Signs of u and v from bits 0 and 1; h < 8: u = x, else u = y; h < 4:
    // v = y, h = 12 or 14: v = x, else v = z.
    const VI<D> one = hn::Set(di, 1), zero = hn::Zero(di);
    const VI<D> su = hn::Sub(one, hn::ShiftLeft<1>(hn::And(h, one)));
    const VI<D> sv = hn::Sub(one, hn::And(h, hn::Set(di, 2)));
    const VI<D> ge8 = hn::Sub(zero, hn::ShiftRight<3>(h));               // all ones if h >= 8
    const VI<D> b2 = hn::Sub(zero, hn::And(hn::ShiftRight<2>(h), one));  // all ones if bit 2
    const VI<D> vx = hn::VecFromMask(di, hn::Eq(hn::And(h, hn::Set(di, 13)), hn::Set(di, 12)));
    *gx = ToReal(d, hn::Or(hn::AndNot(ge8, su), hn::And(hn::And(sv, ge8), vx)));
    *gy = ToReal(d, hn::Or(hn::AndNot(b2, hn::AndNot(ge8, sv)), hn::And(su, ge8)));
    *gz = ToReal(d, hn::Or(hn::And(hn::AndNot(ge8, sv), b2), hn::AndNot(vx, hn::And(sv, ge8))));
  }
}

// Grad2 (noise.h) of hashes h & 7: (±1, ±1) for h < 4, (±1, 0) for 4 and
// 5, (0, ±1) for 6 and 7. Float vectors of 8 or 16 lanes look it up in a
// table (twice over for 16: the index is h & 15); others compute it.
template <class D>
HWY_INLINE void Grad2(D d, VI<D> h, V<D>* gx, V<D>* gy) {
  using T = hn::TFromD<D>;
  const IndexTag<D> di;
  constexpr size_t kLanes = hn::MaxLanes(D());
  if constexpr (sizeof(T) == 4 && (kLanes == 8 || kLanes == 16)) {
    static constexpr T kX[16] = {1, -1, 1, -1, 1, -1, 0, 0, 1, -1, 1, -1, 1, -1, 0, 0};
    static constexpr T kY[16] = {1, 1, -1, -1, 0, 0, 1, -1, 1, 1, -1, -1, 0, 0, 1, -1};
    const auto idx = hn::IndicesFromVec(d, hn::And(h, hn::Set(di, int32_t{kLanes - 1})));
    *gx = hn::TableLookupLanes(hn::LoadU(d, kX), idx);
    *gy = hn::TableLookupLanes(hn::LoadU(d, kY), idx);
    return;
  }
  h = hn::And(h, hn::Set(di, 7));
  const VI<D> one = hn::Set(di, 1);
  const VI<D> s0 = hn::Sub(one, hn::ShiftLeft<1>(hn::And(h, one)));
  const VI<D> s1 = hn::Sub(one, hn::And(h, hn::Set(di, 2)));
  const VI<D> lt4 = hn::VecFromMask(di, hn::Lt(h, hn::Set(di, 4)));
  const VI<D> lt6 = hn::VecFromMask(di, hn::Lt(h, hn::Set(di, 6)));
  *gx = ToReal(d, hn::And(s0, lt6));
  *gy = ToReal(d, hn::Or(hn::And(s1, lt4), hn::AndNot(lt6, s0)));
}

// Grad4 (noise.h) of hashes h & 31: component h >> 3 is zero, the others
// are ±1 by the bits 0, 1, 2 of h in axis order. AVX-512 floats look the
// table up (one two-table permute per component, vpermi2ps); others compute
// it.
template <class D>
HWY_INLINE void Grad4(D d, VI<D> h, V<D> (&g)[4]) {
  const IndexTag<D> di;
  h = hn::And(h, hn::Set(di, 31));
  // 16 float lanes exist only on the AVX-512 targets (simd.cc allows x86
  // targets only).
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
  using T = hn::TFromD<D>;
  if constexpr (sizeof(T) == 4 && hn::MaxLanes(D()) == 16) {
    const auto& table = fbm_kernels_internal::kGrad4<T>;
    for (int k = 0; k < 4; ++k) {
      g[k] = V<D>{_mm512_permutex2var_ps(hn::LoadU(d, table.g[k]).raw, h.raw,
                                         hn::LoadU(d, table.g[k] + 16).raw)};
    }
    return;
  }
#endif
  const VI<D> one = hn::Set(di, 1);
  const VI<D> za = hn::ShiftRight<3>(h);
  const VI<D> s0 = hn::Sub(one, hn::ShiftLeft<1>(hn::And(h, one)));
  const VI<D> s1 = hn::Sub(one, hn::And(h, hn::Set(di, 2)));
  const VI<D> s2 = hn::Sub(one, hn::ShiftRight<1>(hn::And(h, hn::Set(di, 4))));
  const auto z0 = hn::Eq(za, hn::Zero(di)), z1 = hn::Eq(za, one);
  const auto z2 = hn::Eq(za, hn::Set(di, 2)), z3 = hn::Eq(za, hn::Set(di, 3));
  g[0] = ToReal(d, hn::IfThenZeroElse(z0, s0));
  g[1] = ToReal(d, hn::IfThenZeroElse(z1, hn::IfThenElse(z0, s0, s1)));
  g[2] = ToReal(d, hn::IfThenZeroElse(z2, hn::IfThenElse(hn::Or(z0, z1), s1, s2)));
  g[3] = ToReal(d, hn::IfThenZeroElse(z3, s2));
}

// The corners of a 3D cell: value g·(f - k) and gradient g of corner k =
// i + 2j + 4l with hash h.
template <int kOrder, class D>
HWY_INLINE ValueGrad<D> Corner3(D d, VI<D> h, int k, const Axis<D>& ax, const Axis<D>& ay,
                                const Axis<D>& az) {
  ValueGrad<D> c;
  ZeroHessian<kOrder>(d, &c);
  Grad3(d, h, &c.g[0], &c.g[1], &c.g[2]);
  const V<D> rx = (k & 1) ? ax.frac1 : ax.frac;
  const V<D> ry = (k & 2) ? ay.frac1 : ay.frac;
  const V<D> rz = (k & 4) ? az.frac1 : az.frac;
  c.v = hn::Add(hn::Add(hn::Mul(c.g[0], rx), hn::Mul(c.g[1], ry)), hn::Mul(c.g[2], rz));
  return c;
}

// The hashes of a 3D cell, computed for every channel before any
// arithmetic, so that the channels' dependent lookups overlap. Gathered:
// the pairs v = (p[AA], p[AA + 1]), (p[BA], ..), (p[AB], ..), (p[BB], ..).
// By bytes: corner k = i + 2j + 4l's hash in byte k & 3 of v[k >> 2].
template <class D>
struct Hashes3 {
  VI<D> v[4];
};

template <class D>
HWY_INLINE VI<D> CornerHash(D d, const Hashes3<D>& h, int k) {
  if constexpr (kByteHash<D>) {
    (void)d;
    return PackedHash<D>(h.v[k >> 2], k & 3);
  } else {
    return (k & 4) ? High(d, h.v[k & 3]) : Low(d, h.v[k & 3]);
  }
}

template <class D>
HWY_INLINE Hashes3<D> Hash3(D d, const Args<hn::TFromD<D>>& args, int c, const Axis<D>& ax,
                            const Axis<D>& ay, const Axis<D>& az, const ByteCells<D>& cells) {
  Hashes3<D> h;
  if constexpr (kByteHash<D>) {
    // [p[X], p[X+1], ..] + [Y, Y, Y+1, Y+1] = [A, B, A+1, B+1]; their
    // entries plus Z index AA, BA, AB, BB; plus one more, the corners 4-7.
    const uint8_t* p = args.bytes[c];
    const VI<D> r1 = ByteLookup(d, p, cells.x01);
    const VI<D> r2 = ByteLookup(d, p, AddBytes(d, r1, cells.y0011));
    const VI<D> i3 = AddBytes(d, r2, cells.z);
    h.v[0] = ByteLookup(d, p, i3);
    h.v[1] = ByteLookup(d, p, AddBytes(d, i3, hn::Set(IndexTag<D>(), 0x01010101)));
  } else {
    (void)cells;
    const int32_t* pairs = args.pairs[c];
    const VI<D> pX = Pair(d, pairs, ax.cell);
    const VI<D> pA = Pair(d, pairs, hn::Add(Low(d, pX), ay.cell));
    const VI<D> pB = Pair(d, pairs, hn::Add(High(d, pX), ay.cell));
    h.v[0] = Pair(d, pairs, hn::Add(Low(d, pA), az.cell));   // AA
    h.v[1] = Pair(d, pairs, hn::Add(Low(d, pB), az.cell));   // BA
    h.v[2] = Pair(d, pairs, hn::Add(High(d, pA), az.cell));  // AB
    h.v[3] = Pair(d, pairs, hn::Add(High(d, pB), az.cell));  // BB
  }
  return h;
}

// Noise3 with gradient, as Noise3Gradient (noise_kernels.h): lerps along x
// as soon as both corners are known, then y, then z. kGrads = 2 leaves out
// ∂/∂z (the time axis of 2D fields).
template <int kGrads, int kOrder, int kSkip = -1, class D>
HWY_INLINE ValueGrad<D> Noise3(D d, const Hashes3<D>& h, const Axis<D>& ax, const Axis<D>& ay,
                               const Axis<D>& az) {
  // Corners (0, 1), (2, 3), (4, 5), (6, 7): hashes p[AA] p[BA], p[AB] p[BB],
  // p[AA + 1] p[BA + 1], p[AB + 1] p[BB + 1].
  auto along_x = [&](int k) {
    return Lerp<0, 3, kOrder, kSkip>(Corner3<kOrder>(d, CornerHash(d, h, k), k, ax, ay, az),
                                     Corner3<kOrder>(d, CornerHash(d, h, k + 1), k + 1, ax, ay, az),
                                     ax.fade, ax.dfade, ax.ddfade);
  };
  const ValueGrad<D> x0 = along_x(0);
  const ValueGrad<D> x1 = along_x(2);
  const ValueGrad<D> y0 = Lerp<1, 3, kOrder, kSkip>(x0, x1, ay.fade, ay.dfade, ay.ddfade);
  const ValueGrad<D> x2 = along_x(4);
  const ValueGrad<D> x3 = along_x(6);
  const ValueGrad<D> y1 = Lerp<1, 3, kOrder, kSkip>(x2, x3, ay.fade, ay.dfade, ay.ddfade);
  return Lerp<(kGrads == 3 ? 2 : -1), kGrads, kOrder, kSkip>(y0, y1, az.fade, az.dfade, az.ddfade);
}

// Noise2 with gradient (x, y).
template <int kOrder, class D>
HWY_INLINE ValueGrad<D> Noise2(D d, const Args<hn::TFromD<D>>& args, int channel,
                               const Axis<D>& ax, const Axis<D>& ay, const ByteCells<D>& cells) {
  // Corner k = i + 2j: hashes p[A], p[B], p[A + 1], p[B + 1].
  VI<D> hash[4];
  if constexpr (kByteHash<D>) {
    // [p[X], p[X+1], ..] + [Y, Y, Y+1, Y+1] = [A, B, A+1, B+1].
    const uint8_t* p = args.bytes[channel];
    const VI<D> r = ByteLookup(d, p, AddBytes(d, ByteLookup(d, p, cells.x01), cells.y0011));
    for (int k = 0; k < 4; ++k) hash[k] = PackedHash<D>(r, k);
  } else {
    (void)cells;
    const int32_t* pairs = args.pairs[channel];
    const VI<D> pX = Pair(d, pairs, ax.cell);
    const VI<D> pA = Pair(d, pairs, hn::Add(Low(d, pX), ay.cell));
    const VI<D> pB = Pair(d, pairs, hn::Add(High(d, pX), ay.cell));
    hash[0] = Low(d, pA);
    hash[1] = Low(d, pB);
    hash[2] = High(d, pA);
    hash[3] = High(d, pB);
  }
  ValueGrad<D> c[4];
  for (int k = 0; k < 4; ++k) {
    Grad2(d, hash[k], &c[k].g[0], &c[k].g[1]);
    c[k].g[2] = hn::Zero(d);  // unused
    ZeroHessian<kOrder>(d, &c[k]);
    const V<D> rx = (k & 1) ? ax.frac1 : ax.frac;
    const V<D> ry = (k & 2) ? ay.frac1 : ay.frac;
    c[k].v = hn::Add(hn::Mul(c[k].g[0], rx), hn::Mul(c[k].g[1], ry));
  }
  const ValueGrad<D> x0 = Lerp<0, 2, kOrder>(c[0], c[1], ax.fade, ax.dfade, ax.ddfade);
  const ValueGrad<D> x1 = Lerp<0, 2, kOrder>(c[2], c[3], ax.fade, ax.dfade, ax.ddfade);
  return Lerp<1, 2, kOrder>(x0, x1, ay.fade, ay.dfade, ay.ddfade);
}

// The hashes of a 4D cell. Gathered, as pairs: corner ijk + 8l has hash
// byte l of hash[ijk]. By bytes: corner k's hash is byte k & 3 of
// hash[k >> 2].
template <class D>
struct Hashes4 {
  VI<D> hash[8];
};

template <class D>
HWY_INLINE VI<D> CornerHash(D d, const Hashes4<D>& h, int k) {
  if constexpr (kByteHash<D>) {
    (void)d;
    return PackedHash<D>(h.hash[k >> 2], k & 3);
  } else {
    return (k & 8) ? High(d, h.hash[k & 7]) : Low(d, h.hash[k & 7]);
  }
}

template <class D>
HWY_INLINE Hashes4<D> Hash4(D d, const Args<hn::TFromD<D>>& args, int channel, const Axis<D>& ax,
                            const Axis<D>& ay, const Axis<D>& az, const Axis<D>& aw,
                            const ByteCells<D>& cells) {
  Hashes4<D> h;
  if constexpr (kByteHash<D>) {
    // As Hash3, a level more: byte i + 2j of r2 is p[p[X + i] + Y + j]; byte
    // ij of r3[k] is p[that + Z + k]; byte ij of hash[k + 2l] is
    // p[r3[k] + W + l], corner ij + 4k + 8l.
    const uint8_t* p = args.bytes[channel];
    const VI<D> one = hn::Set(IndexTag<D>(), 0x01010101);
    const VI<D> r1 = ByteLookup(d, p, cells.x01);
    const VI<D> i2 = AddBytes(d, ByteLookup(d, p, AddBytes(d, r1, cells.y0011)), cells.z);
    const VI<D> r3[2] = {ByteLookup(d, p, i2), ByteLookup(d, p, AddBytes(d, i2, one))};
    for (int k = 0; k < 2; ++k) {
      const VI<D> i4 = AddBytes(d, r3[k], cells.w);
      h.hash[k] = ByteLookup(d, p, i4);
      h.hash[k + 2] = ByteLookup(d, p, AddBytes(d, i4, one));
    }
    return h;
  }
  (void)cells;
  const int32_t* pairs = args.pairs[channel];
  // Level by level: p[X + i] + Y, then p[. + j] + Z, then p[. + k] + W, then
  // the hashes p[. + l]; index (i, j, k, l) packed as i + 2j + 4k + 8l.
  const VI<D> pX = Pair(d, pairs, ax.cell);
  const VI<D> a[2] = {hn::Add(Low(d, pX), ay.cell), hn::Add(High(d, pX), ay.cell)};
  VI<D> b[4];
  for (int i = 0; i < 2; ++i) {
    const VI<D> p = Pair(d, pairs, a[i]);
    b[i] = hn::Add(Low(d, p), az.cell);       // j = 0
    b[i + 2] = hn::Add(High(d, p), az.cell);  // j = 1
  }
  VI<D> c[8];
  for (int ij = 0; ij < 4; ++ij) {
    const VI<D> p = Pair(d, pairs, b[ij]);
    c[ij] = hn::Add(Low(d, p), aw.cell);       // k = 0
    c[ij + 4] = hn::Add(High(d, p), aw.cell);  // k = 1
  }
  for (int ijk = 0; ijk < 8; ++ijk) h.hash[ijk] = Pair(d, pairs, c[ijk]);
  return h;
}

// Noise4 with gradient (x, y, z); the fourth axis (time) is not spatial.
// Lerps as noise.h's Noise4: along x, then y, z and w.
template <int kOrder, int kSkip = -1, class D>
HWY_INLINE ValueGrad<D> Noise4(D d, const Hashes4<D>& hashes, const Axis<D>& ax, const Axis<D>& ay,
                               const Axis<D>& az, const Axis<D>& aw) {
  auto corner = [&](int k) {
    V<D> g[4];
    Grad4(d, CornerHash(d, hashes, k), g);
    const V<D> rx = (k & 1) ? ax.frac1 : ax.frac;
    const V<D> ry = (k & 2) ? ay.frac1 : ay.frac;
    const V<D> rz = (k & 4) ? az.frac1 : az.frac;
    const V<D> rw = (k & 8) ? aw.frac1 : aw.frac;
    ValueGrad<D> out;
    ZeroHessian<kOrder>(d, &out);
    out.v = hn::Add(hn::Add(hn::Add(hn::Mul(g[0], rx), hn::Mul(g[1], ry)), hn::Mul(g[2], rz)),
                    hn::Mul(g[3], rw));
    for (int m = 0; m < 3; ++m) out.g[m] = g[m];
    return out;
  };
  // Along x for each (j, k, l), then y, z, w, each as soon as its inputs are.
  ValueGrad<D> z[2];
  for (int l = 0; l < 2; ++l) {
    ValueGrad<D> y[2];
    for (int kk = 0; kk < 2; ++kk) {
      ValueGrad<D> x[2];
      for (int j = 0; j < 2; ++j) {
        const int base = 2 * j + 4 * kk + 8 * l;
        x[j] =
            Lerp<0, 3, kOrder, kSkip>(corner(base), corner(base + 1), ax.fade, ax.dfade, ax.ddfade);
      }
      y[kk] = Lerp<1, 3, kOrder, kSkip>(x[0], x[1], ay.fade, ay.dfade, ay.ddfade);
    }
    z[l] = Lerp<2, 3, kOrder, kSkip>(y[0], y[1], az.fade, az.dfade, az.ddfade);
  }
  return Lerp<-1, 3, kOrder, kSkip>(z[0], z[1], aw.fade, aw.dfade, aw.ddfade);
}

// Adds band weight times noise to channel c's sums at lanes [i, i + N):
// value += w n, gradient += ∇n (w f) (+ ∇w n with a region), as FbmGradient3;
// with kOrder = 2 also Hessian += H_n (w f²) (+ H_w n + f (∇w ∇nᵀ + ∇n ∇wᵀ)).
template <int kDims, int kOrder, int kSkip = -1, class D, typename T = hn::TFromD<D>>
HWY_INLINE void Accumulate(D d, const Args<T>& args, int b, const ValueGrad<D>& n, int c,
                           size_t i) {
  const FbmBands<T>& bands = *args.bands;
  FbmBlock<T>* blk = args.block;
  const T a = bands.amplitude[b];
  const T f = bands.frequency[b];
  T* value = blk->value[c] + i;
  auto add_hessian = [&](int slot, V<D> term) {
    T* h = args.block2->hessian[c][slot] + i;
    hn::Store(hn::Add(hn::Load(d, h), term), d, h);
  };
  if (!bands.region_enabled) {
    const V<D> wf = hn::Set(d, a * f);
    hn::Store(hn::Add(hn::Load(d, value), hn::Mul(hn::Set(d, a), n.v)), d, value);
    for (int k = 0; k < kDims; ++k) {
      if (k == kSkip) continue;
      T* g = blk->gradient[c][k] + i;
      hn::Store(hn::Add(hn::Load(d, g), hn::Mul(n.g[k], wf)), d, g);
    }
    if constexpr (kOrder == 2) {
      const V<D> wf2 = hn::Set(d, a * f * f);
      for (int p = 0; p < kDims; ++p) {
        for (int q = p; q < kDims; ++q) {
          add_hessian(kHessianSlot[p][q], hn::Mul(n.h[kHessianSlot[p][q]], wf2));
        }
      }
    }
    return;
  }
  // Band weight w = a (1 + (g - 1) s(x)) and its gradient a (g - 1) ∇s; the
  // value is (n a) (s (g - 1) + 1), fbm.h's expression.
  const T g1 = bands.region_gain[b] - T(1);
  const V<D> s1 = hn::Add(hn::Mul(hn::Load(d, blk->blend + i), hn::Set(d, g1)), hn::Set(d, T(1)));
  const V<D> w = hn::Mul(hn::Set(d, a), s1);
  const V<D> wf = hn::Mul(w, hn::Set(d, f));
  const V<D> ag1 = hn::Set(d, a * g1);
  hn::Store(hn::Add(hn::Load(d, value), hn::Mul(hn::Mul(n.v, hn::Set(d, a)), s1)), d, value);
  V<D> dw[3];  // ∇w
  for (int k = 0; k < kDims; ++k) {
    dw[k] = hn::Mul(hn::Load(d, blk->blend_grad[k] + i), ag1);
    if (k == kSkip) continue;
    T* g = blk->gradient[c][k] + i;
    V<D> sum = hn::Add(hn::Load(d, g), hn::Mul(n.g[k], wf));
    sum = hn::Add(sum, hn::Mul(dw[k], n.v));
    hn::Store(sum, d, g);
  }
  if constexpr (kOrder == 2) {
    const V<D> wf2 = hn::Mul(wf, hn::Set(d, f));
    const V<D> fv = hn::Set(d, f);
    for (int p = 0; p < kDims; ++p) {
      for (int q = p; q < kDims; ++q) {
        const int slot = kHessianSlot[p][q];
        V<D> term = hn::Mul(n.h[slot], wf2);
        term = hn::Add(term,
                       hn::Mul(hn::Mul(hn::Load(d, args.block2->blend_hess[slot] + i), ag1), n.v));
        term = hn::Add(term, hn::Mul(hn::Mul(dw[p], fv), n.g[q]));
        term = hn::Add(term, hn::Mul(hn::Mul(dw[q], fv), n.g[p]));
        add_hessian(slot, term);
      }
    }
  }
}

// Lanes [i, i + Lanes(d)) of the block: every band, every channel.
template <int kDims, bool kTime, int kOrder, class D, typename T = hn::TFromD<D>>
HWY_INLINE void Group(D d, const Args<T>& args, size_t i) {
  const FbmBands<T>& bands = *args.bands;
  FbmBlock<T>* blk = args.block;
  const NoiseFade fade = bands.fade;
  const int channels = args.channels;
  for (int c = 0; c < channels; ++c) {
    hn::Store(hn::Zero(d), d, blk->value[c] + i);
    for (int k = 0; k < kDims; ++k) hn::Store(hn::Zero(d), d, blk->gradient[c][k] + i);
    if constexpr (kOrder == 2) {
      for (int k = 0; k < 6; ++k) hn::Store(hn::Zero(d), d, args.block2->hessian[c][k] + i);
    }
  }
  V<D> x[kDims];
  for (int k = 0; k < kDims; ++k) x[k] = hn::Load(d, blk->x[k] + i);
  for (int b = bands.first; b < bands.last; ++b) {
    const T shift = static_cast<T>(b);
    const T f = bands.frequency[b];
    Axis<D> axes[kDims + 1];
    for (int k = 0; k < kDims; ++k) {
      const T s = shift * T(kFbmOctaveShift[k]);
      axes[k] = SetAxis<kOrder>(d, hn::Add(hn::Mul(x[k], hn::Set(d, f)), hn::Set(d, s)), fade);
    }
    if constexpr (kTime) {
      const T q = args.time_coord + shift * T(kFbmOctaveShift[kDims]);
      axes[kDims] = SetAxis<kOrder>(d, hn::Set(d, q), fade);
    }
    const ByteCells<D> cells = MakeByteCells<kDims + (kTime ? 1 : 0)>(d, axes);
    if constexpr (kDims == 3 && kTime) {
      // Channel by channel: with 15 gathers each, the channels' hashes
      // gathered up front only add spills.
      for (int c = 0; c < channels; ++c) {
        const Hashes4<D> h = Hash4(d, args, c, axes[0], axes[1], axes[2], axes[3], cells);
        Accumulate<3, kOrder>(d, args, b, Noise4<kOrder>(d, h, axes[0], axes[1], axes[2], axes[3]),
                              c, i);
      }
    } else if constexpr (kDims == 3 || kTime) {
      // 3D noise: steady 3D, or 2D with the time axis.
      Hashes3<D> h[3];
      for (int c = 0; c < channels; ++c) h[c] = Hash3(d, args, c, axes[0], axes[1], axes[2], cells);
      if constexpr (kDims == 3 && kOrder == 1) {
        if (args.skip_own_axis) {
          Accumulate<3, 1, 0>(d, args, b, Noise3<3, 1, 0>(d, h[0], axes[0], axes[1], axes[2]), 0,
                              i);
          Accumulate<3, 1, 1>(d, args, b, Noise3<3, 1, 1>(d, h[1], axes[0], axes[1], axes[2]), 1,
                              i);
          Accumulate<3, 1, 2>(d, args, b, Noise3<3, 1, 2>(d, h[2], axes[0], axes[1], axes[2]), 2,
                              i);
          continue;
        }
      }
      for (int c = 0; c < channels; ++c) {
        Accumulate<kDims, kOrder>(d, args, b,
                                  Noise3<kDims, kOrder>(d, h[c], axes[0], axes[1], axes[2]), c, i);
      }
    } else {
      for (int c = 0; c < channels; ++c) {
        Accumulate<2, kOrder>(d, args, b, Noise2<kOrder>(d, args, c, axes[0], axes[1], cells), c,
                              i);
      }
    }
  }
}

template <int kDims, bool kTime, int kOrder, typename T>
HWY_INLINE void GradientBlockOf(const Args<T>& args) {
  const hn::ScalableTag<T> d;
  const size_t lanes = hn::Lanes(d);
  const size_t n = static_cast<size_t>(args.block->n);
  size_t i = 0;
  for (; i + lanes <= n; i += lanes) Group<kDims, kTime, kOrder>(d, args, i);
  // The rest by 128-bit vectors (a single point costs 4 lanes, not 16).
  const hn::CappedTag<T, 16 / sizeof(T)> d128;
  for (; i < n; i += hn::Lanes(d128)) Group<kDims, kTime, kOrder>(d128, args, i);
}

template <int kOrder, typename T>
HWY_INLINE void GradientBlock(const Args<T>& args) {
  if (args.dims == 3) {
    args.has_time ? GradientBlockOf<3, true, kOrder>(args)
                  : GradientBlockOf<3, false, kOrder>(args);
  } else {
    args.has_time ? GradientBlockOf<2, true, kOrder>(args)
                  : GradientBlockOf<2, false, kOrder>(args);
  }
}

void GradientBlockF32(const Args<float>& args) { GradientBlock<1>(args); }
void GradientBlockF64(const Args<double>& args) { GradientBlock<1>(args); }
void HessianBlockF32(const Args<float>& args) { GradientBlock<2>(args); }
void HessianBlockF64(const Args<double>& args) { GradientBlock<2>(args); }

}  // namespace HWY_NAMESPACE
}  // namespace eddy
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace eddy {

HWY_EXPORT(GradientBlockF32);
HWY_EXPORT(GradientBlockF64);
HWY_EXPORT(HessianBlockF32);
HWY_EXPORT(HessianBlockF64);

namespace {

using fbm_kernels_internal::Args;

// The region weight s(x), its gradient and (with `hessian`) its Hessian per
// point, by jets, exactly as FbmGradient3 (fbm.h) computes the first two.
template <typename T, int Dims, typename J>
void RegionBlend(const FbmBands<T>& bands, FbmBlock<T>* blk, T (*hessian)[FbmBlock<T>::kSize]) {
  for (int i = 0; i < blk->n; ++i) {
    std::array<J, Dims> xj;
    for (int k = 0; k < Dims; ++k) xj[k] = J::Variable(blk->x[k][i], k);
    const J s = FbmRegionBlend<J, Dims>(bands, xj);
    blk->blend[i] = s.v;
    for (int k = 0; k < Dims; ++k) blk->blend_grad[k][i] = s.d[k];
    if constexpr (J::kOrder == 2) {
      for (int a = 0; a < Dims; ++a) {
        for (int b = a; b < Dims; ++b) hessian[kHessianSlot[a][b]][i] = s.h[a][b];
      }
    }
  }
  // Padding lanes are computed too: give them defined weights.
  const int padded = std::min(FbmBlock<T>::kSize, (blk->n + 3) / 4 * 4);
  for (int i = blk->n; i < padded; ++i) {
    blk->blend[i] = T(0);
    for (int k = 0; k < Dims; ++k) blk->blend_grad[k][i] = T(0);
    if (hessian != nullptr) {
      for (int k = 0; k < 6; ++k) hessian[k][i] = T(0);
    }
  }
}

template <typename T>
Args<T> Prepare(const FbmBands<T>& bands, const Permutation* const* perms, int channels, int dims,
                bool has_time, T time_coord, FbmBlock<T>* block, FbmBlock2<T>* block2,
                const int32_t* (&pairs)[3], const uint8_t* (&bytes)[3]) {
  EDDY_DCHECK_GE(channels, 1);
  EDDY_DCHECK_LE(channels, 3);
  EDDY_DCHECK(dims == 2 || dims == 3);
  for (int c = 0; c < channels; ++c) {
    pairs[c] = perms[c]->pairs();
    bytes[c] = perms[c]->bytes();
  }
  if (bands.region_enabled) {
    if (block2 != nullptr) {
      if (dims == 3) {
        RegionBlend<T, 3, Jet2<T, 3>>(bands, block, block2->blend_hess);
      } else {
        RegionBlend<T, 2, Jet2<T, 2>>(bands, block, block2->blend_hess);
      }
    } else if (dims == 3) {
      RegionBlend<T, 3, Jet1<T, 3>>(bands, block, nullptr);
    } else {
      RegionBlend<T, 2, Jet1<T, 2>>(bands, block, nullptr);
    }
  }
  return Args<T>{&bands, pairs, bytes, channels, dims, has_time, time_coord, block, block2, false};
}

}  // namespace

namespace {

// The dispatched kernel of order 1 (gradients) or 2 (Hessians too) for T.
template <int kOrder, typename T>
void Run(const Args<T>& args) {
  if constexpr (std::is_same_v<T, float>) {
    kOrder == 1 ? HWY_DYNAMIC_DISPATCH(GradientBlockF32)(args)
                : HWY_DYNAMIC_DISPATCH(HessianBlockF32)(args);
  } else {
    kOrder == 1 ? HWY_DYNAMIC_DISPATCH(GradientBlockF64)(args)
                : HWY_DYNAMIC_DISPATCH(HessianBlockF64)(args);
  }
}

template <typename T>
void GradientBlock(const FbmBands<T>& bands, const Permutation* const* perms, int channels,
                   int dims, bool has_time, T time_coord, FbmBlock<T>* block, bool skip_own_axis) {
  const int32_t* pairs[3];
  const uint8_t* bytes[3];
  Args<T> args =
      Prepare<T>(bands, perms, channels, dims, has_time, time_coord, block, nullptr, pairs, bytes);
  args.skip_own_axis = skip_own_axis;
  Run<1>(args);
}

template <typename T>
void HessianBlock(const FbmBands<T>& bands, const Permutation* const* perms, int channels, int dims,
                  bool has_time, T time_coord, FbmBlock2<T>* block) {
  const int32_t* pairs[3];
  const uint8_t* bytes[3];
  Run<2>(
      Prepare<T>(bands, perms, channels, dims, has_time, time_coord, block, block, pairs, bytes));
}

}  // namespace

void FbmGradientBlock(const FbmBands<float>& bands, const Permutation* const* perms, int channels,
                      int dims, bool has_time, float time_coord, FbmBlock<float>* block) {
  GradientBlock(bands, perms, channels, dims, has_time, time_coord, block, false);
}
void FbmGradientBlock(const FbmBands<double>& bands, const Permutation* const* perms, int channels,
                      int dims, bool has_time, double time_coord, FbmBlock<double>* block) {
  GradientBlock(bands, perms, channels, dims, has_time, time_coord, block, false);
}

void CurlPotentialBlock(const FbmBands<float>& bands, const Permutation* const* perms,
                        bool has_time, float time_coord, FbmBlock<float>* block) {
  GradientBlock(bands, perms, 3, 3, has_time, time_coord, block, true);
}
void CurlPotentialBlock(const FbmBands<double>& bands, const Permutation* const* perms,
                        bool has_time, double time_coord, FbmBlock<double>* block) {
  GradientBlock(bands, perms, 3, 3, has_time, time_coord, block, true);
}

void FbmGradientHessianBlock(const FbmBands<float>& bands, const Permutation* const* perms,
                             int channels, int dims, bool has_time, float time_coord,
                             FbmBlock2<float>* block) {
  HessianBlock(bands, perms, channels, dims, has_time, time_coord, block);
}
void FbmGradientHessianBlock(const FbmBands<double>& bands, const Permutation* const* perms,
                             int channels, int dims, bool has_time, double time_coord,
                             FbmBlock2<double>* block) {
  HessianBlock(bands, perms, channels, dims, has_time, time_coord, block);
}

}  // namespace eddy
#endif  // HWY_ONCE

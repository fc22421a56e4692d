#include "server/analysis/sampling.h"

#include <algorithm>
#include <memory>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "glm/glm.hpp"
#include "server/field/fbm_kernels.h"
#include "server/field/field.h"
#include "server/field/jet.h"
#include "server/field/noise.h"
#include "server/field/permutation.h"
#include "server/util/check.h"
#include "server/util/status.h"

namespace eddy {
namespace {

// Calls run(begin, end) on consecutive ranges of at most kSamplesPerPoll of
// `count` samples, polling should_cancel before each range.
template <typename Run>
absl::Status ForEachChunk(int64_t count, const std::function<bool()>& should_cancel, Run&& run) {
  for (int64_t begin = 0; begin < count; begin += kSamplesPerPoll) {
    if (should_cancel != nullptr && should_cancel()) {
      return absl::CancelledError("sampling cancelled");
    }
    run(begin, std::min(count, begin + kSamplesPerPoll));
  }
  return absl::OkStatus();
}

// 4D noise functions (2D and 3D run the SIMD kernels): return the value at
// x and, when gradient is not null, write its analytic gradient (4 values).
class Perlin4Sampler {
 public:
  explicit Perlin4Sampler(uint64_t seed) : perm_(seed) {}
  double operator()(const double* x, double* gradient) const {
    glm::dvec4 g;
    const double value =
        Noise4(perm_, glm::dvec4(x[0], x[1], x[2], x[3]), gradient != nullptr ? &g : nullptr);
    if (gradient != nullptr) {
      for (int k = 0; k < 4; ++k) gradient[k] = g[k];
    }
    return value;
  }

 private:
  Permutation perm_;
};

template <int D>
class NearestGradientSampler {
 public:
  explicit NearestGradientSampler(uint64_t seed) : perm_(seed) {}
  double operator()(const double* x, double* gradient) const {
    std::array<double, D> p, g;
    for (int k = 0; k < D; ++k) p[k] = x[k];
    const double value = NearestGradientNoise<D>(perm_, p, gradient != nullptr ? &g : nullptr);
    if (gradient != nullptr) {
      for (int k = 0; k < D; ++k) gradient[k] = g[k];
    }
    return value;
  }

 private:
  Permutation perm_;
};

// FbmNoise4: values on plain doubles; gradients from Jet1 (the same value
// arithmetic).
class Fbm4Sampler {
 public:
  Fbm4Sampler(const FbmParams& params, uint64_t seed) : bands_(params), perm_(seed) {}
  double operator()(const double* x, double* gradient) const {
    if (gradient == nullptr) {
      return FbmNoise4(bands_, perm_, std::array<double, 4>{x[0], x[1], x[2], x[3]});
    }
    using J = Jet1<double, 4>;
    std::array<J, 4> q;
    for (int k = 0; k < 4; ++k) q[k] = J::Variable(x[k], k);
    const J value = FbmNoise4(bands_, perm_, q);
    for (int k = 0; k < 4; ++k) gradient[k] = value.d[k];
    return value.v;
  }

 private:
  FbmBands<double> bands_;
  Permutation perm_;
};

template <typename Sampler>
absl::Status SampleWith(const Sampler& noise, const SampleSet& where, double* values,
                        double* gradients, const std::function<bool()>& should_cancel) {
  const int d = where.dimension;
  return ForEachChunk(where.count, should_cancel, [&](int64_t begin, int64_t end) {
    double x[kMaxSampleDimension];
    for (int64_t i = begin; i < end; ++i) {
      where.Position(i, x);
      values[i] = noise(x, gradients != nullptr ? gradients + i * d : nullptr);
    }
  });
}

// 2D and 3D noise by the SIMD kernel (fbm_kernels.h), block by block:
// Perlin noise is one band of frequency and amplitude 1, whose value and
// gradient are Noise2/Noise3's (fbm.h's expression is a_0 N(x * 1 + 0)).
template <int D>
absl::Status SampleNoiseByKernel(const FbmParams& fbm, uint64_t seed, const SampleSet& where,
                                 double* values, double* gradients,
                                 const std::function<bool()>& should_cancel) {
  const FbmBands<double> bands(fbm);
  const Permutation perm(seed);
  const Permutation* const perms[1] = {&perm};
  constexpr int64_t kBlock = FbmBlock<double>::kSize;
  FbmBlock<double> block;
  return ForEachChunk(where.count, should_cancel, [&](int64_t begin, int64_t end) {
    for (int64_t b = begin; b < end; b += kBlock) {
      const int n = static_cast<int>(std::min(kBlock, end - b));
      double xs[D][kBlock];
      double x[D];
      for (int j = 0; j < n; ++j) {
        where.Position(b + j, x);
        for (int k = 0; k < D; ++k) xs[k][j] = x[k];
      }
      block.SetPoints(n, xs[0], xs[1], D == 3 ? xs[D - 1] : nullptr);
      FbmGradientBlock(bands, perms, 1, D, /*has_time=*/false, 0.0, &block);
      for (int j = 0; j < n; ++j) {
        values[b + j] = block.value[0][j];
        if (gradients == nullptr) continue;
        for (int k = 0; k < D; ++k) gradients[(b + j) * D + k] = block.gradient[0][k][j];
      }
    }
  });
}

template <int D>
absl::Status SampleNoiseD(const NoiseParams& params, const SampleSet& where, double* values,
                          double* gradients, const std::function<bool()>& should_cancel) {
  if (params.kind == NoiseKind::kNearestGradient) {
    return SampleWith(NearestGradientSampler<D>(params.seed), where, values, gradients,
                      should_cancel);
  }
  if constexpr (D == 4) {
    switch (params.kind) {
      case NoiseKind::kPerlin:
        return SampleWith(Perlin4Sampler(params.seed), where, values, gradients, should_cancel);
      case NoiseKind::kFbm:
        return SampleWith(Fbm4Sampler(params.fbm, params.seed), where, values, gradients,
                          should_cancel);
      case NoiseKind::kNearestGradient:
        break;  // above
    }
    return absl::InternalError("SampleNoise: unknown noise kind");
  } else {
    FbmParams fbm = params.fbm;
    if (params.kind == NoiseKind::kPerlin) {
      fbm = FbmParams();
      fbm.octaves = 1;
      fbm.frequency = 1;
    }
    return SampleNoiseByKernel<D>(fbm, params.seed, where, values, gradients, should_cancel);
  }
}

// Positions and velocities of one chunk in structure-of-arrays form, for
// the fields' batch kernels; with `jacobians`, room for them too.
template <int D>
struct ChunkBuffers {
  ChunkBuffers(int64_t count, bool jacobians) {
    const size_t n = static_cast<size_t>(std::min(count, kSamplesPerPoll));
    for (int k = 0; k < D; ++k) {
      xs[k].resize(n);
      vs[k].resize(n);
    }
    if (jacobians) jacs.resize(n);
  }
  // Fills the positions of samples [begin, end) and sets the views.
  void Load(const SampleSet& where, int64_t begin, int64_t end) {
    in.size = out.size = static_cast<size_t>(end - begin);
    for (int k = 0; k < D; ++k) {
      in.axis[k] = xs[k].data();
      out.axis[k] = vs[k].data();
    }
    double x[D];
    for (size_t j = 0; j < in.size; ++j) {
      where.Position(begin + static_cast<int64_t>(j), x);
      for (int k = 0; k < D; ++k) xs[k][j] = x[k];
    }
  }
  std::array<std::vector<double>, D> xs, vs;
  std::vector<glm::mat<D, D, double>> jacs;  // GLM column-major: jac[c][r] = ∂v_r/∂x_c
  ConstSoaView<double, D> in;
  SoaView<double, D> out;
};

// Velocity (with the Jacobian and its trace when asked) of samples
// [begin, end): the field's batch kernel over one chunk.
template <int D>
void VelocityChunk(const VelocityField<double, D>& field, double time, const SampleSet& where,
                   int64_t begin, int64_t end, ChunkBuffers<D>* buf, const VelocityOutputs& out) {
  buf->Load(where, begin, end);
  const bool jacobians = !buf->jacs.empty();
  if (jacobians) {
    field.VelocityJacobianBatch(buf->in, time, buf->out, buf->jacs.data());
  } else {
    field.VelocityBatch(buf->in, time, buf->out);
  }
  for (size_t j = 0; j < buf->in.size; ++j) {
    const int64_t i = begin + static_cast<int64_t>(j);
    for (int k = 0; k < D; ++k) out.velocity[i * D + k] = buf->vs[k][j];
    if (!jacobians) continue;
    const glm::mat<D, D, double>& jac = buf->jacs[j];
    if (out.jacobian != nullptr) {
      double* row = out.jacobian + i * D * D;  // row-major: row[r * D + c] = ∂v_r/∂x_c
      for (int r = 0; r < D; ++r) {
        for (int c = 0; c < D; ++c) row[r * D + c] = jac[c][r];
      }
    }
    if (out.divergence != nullptr) {
      double trace = 0;
      for (int k = 0; k < D; ++k) trace += jac[k][k];
      out.divergence[i] = trace;
    }
  }
}

template <int D>
absl::Status SampleVelocityD(const FieldParams& params, double time, const SampleSet& where,
                             const VelocityOutputs& out,
                             const std::function<bool()>& should_cancel) {
  const std::unique_ptr<VelocityField<double, D>> field = MakeField<double, D>(params);
  ChunkBuffers<D> buf(where.count, out.jacobian != nullptr || out.divergence != nullptr);
  return ForEachChunk(where.count, should_cancel, [&](int64_t begin, int64_t end) {
    VelocityChunk<D>(*field, time, where, begin, end, &buf, out);
  });
}

}  // namespace

SampleSet SampleSet::Points(int dimension, const double* coords, int64_t count) {
  EDDY_DCHECK(dimension >= 1 && dimension <= kMaxSampleDimension);
  EDDY_DCHECK_GE(count, 0);
  SampleSet set;
  set.dimension = dimension;
  set.count = count;
  set.coords = coords;
  return set;
}

SampleSet SampleSet::Grid(int dimension, const std::array<uint32_t, kMaxSampleDimension>& counts,
                          const std::array<double, kMaxSampleDimension>& min,
                          const std::array<double, kMaxSampleDimension>& max) {
  EDDY_DCHECK(dimension >= 1 && dimension <= kMaxSampleDimension);
  SampleSet set;
  set.dimension = dimension;
  set.count = 1;
  for (int k = 0; k < dimension; ++k) {
    EDDY_DCHECK_GE(counts[k], 1u);
    const uint32_t c = counts[k];
    set.count *= c;
    set.counts[k] = c;
    set.min[k] = min[k];
    set.spacing[k] = c > 1 ? (max[k] - min[k]) / static_cast<double>(c - 1) : 0.0;
  }
  return set;
}

void SampleSet::Position(int64_t i, double* x) const {
  if (coords != nullptr) {
    for (int k = 0; k < dimension; ++k) x[k] = coords[i * dimension + k];
    return;
  }
  for (int k = 0; k < dimension; ++k) {
    const int64_t ik = i % counts[k];
    i /= counts[k];
    x[k] = min[k] + static_cast<double>(ik) * spacing[k];
  }
}

absl::Status ValidateNoiseParams(const NoiseParams& params, const std::string& prefix) {
  EDDY_RETURN_IF_ERROR(CheckIntRange(prefix + "dimension", params.dimension, 2, 4));
  switch (params.kind) {
    case NoiseKind::kPerlin:
    case NoiseKind::kNearestGradient:
      return absl::OkStatus();
    case NoiseKind::kFbm:
      return ValidateFbmParams(params.fbm, prefix + "fbm.");
  }
  return absl::InvalidArgumentError(
      absl::StrCat(prefix, "kind = ", static_cast<int>(params.kind), " is unknown"));
}

absl::Status SampleNoise(const NoiseParams& params, const SampleSet& where, double* values,
                         double* gradients, const std::function<bool()>& should_cancel) {
  EDDY_DCHECK_EQ(where.dimension, params.dimension);
  EDDY_DCHECK(values != nullptr);
  switch (params.dimension) {
    case 2:
      return SampleNoiseD<2>(params, where, values, gradients, should_cancel);
    case 3:
      return SampleNoiseD<3>(params, where, values, gradients, should_cancel);
    default:
      EDDY_DCHECK_EQ(params.dimension, 4);
      return SampleNoiseD<4>(params, where, values, gradients, should_cancel);
  }
}

absl::Status SampleVelocity(const FieldParams& field, double time, const SampleSet& where,
                            const VelocityOutputs& out,
                            const std::function<bool()>& should_cancel) {
  EDDY_DCHECK_EQ(where.dimension, field.dimension);
  EDDY_DCHECK(out.velocity != nullptr);
  if (field.dimension == 2) return SampleVelocityD<2>(field, time, where, out, should_cancel);
  EDDY_DCHECK_EQ(field.dimension, 3);
  return SampleVelocityD<3>(field, time, where, out, should_cancel);
}

}  // namespace eddy

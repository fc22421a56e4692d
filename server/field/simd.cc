#include "server/field/simd.h"

#include <cstdint>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "hwy/targets.h"

namespace eddy {
namespace {

// The Highway target of each SimdTarget but kAuto. HWY_TARGETS here is the
// set fbm_kernels.cc is compiled for: both files see the same
// HWY_DISABLED_TARGETS (server/CMakeLists.txt).
// Highway's portable fallback: HWY_SCALAR with GCC, HWY_EMU128 with clang
// (both plain C++, one or four lanes).
constexpr int64_t kFallback = (HWY_TARGETS & HWY_EMU128) ? HWY_EMU128 : HWY_SCALAR;

struct TargetBits {
  SimdTarget target;
  int64_t bits;
};
constexpr TargetBits kTargets[] = {
    {SimdTarget::kAvx512Vbmi, HWY_AVX3_DL},
    {SimdTarget::kAvx512, HWY_AVX3},
    {SimdTarget::kAvx2, HWY_AVX2},
    {SimdTarget::kSse4, HWY_SSE4},
    {SimdTarget::kScalar, kFallback},
};
static_assert((HWY_TARGETS & ~(HWY_AVX3_DL | HWY_AVX3 | HWY_AVX2 | HWY_SSE4 | kFallback)) == 0,
              "a compiled Highway target has no SimdTarget");

constexpr SimdTarget kNamed[] = {SimdTarget::kAuto,  SimdTarget::kAvx512Vbmi, SimdTarget::kAvx512,
                                 SimdTarget::kAvx2,  SimdTarget::kSse4,       SimdTarget::kScalar};

int64_t BitsOf(SimdTarget target) {
  for (const TargetBits& t : kTargets) {
    if (t.target == target) return t.bits;
  }
  return 0;
}

// The CPU's targets among the compiled ones, read once, before any choice
// (every choice goes through UseSimdTarget, which reads this first).
int64_t CpuTargets() {
  static const int64_t cpu = (hwy::SupportedTargets() & HWY_TARGETS) | kFallback;
  return cpu;
}

std::string Names(const std::vector<SimdTarget>& targets) {
  return absl::StrJoin(targets, ", ", [](std::string* out, SimdTarget t) {
    absl::StrAppend(out, SimdTargetName(t));
  });
}

}  // namespace

std::string SimdTargetName(SimdTarget target) {
  switch (target) {
    case SimdTarget::kAuto:
      return "auto";
    case SimdTarget::kAvx512Vbmi:
      return "avx512vbmi";
    case SimdTarget::kAvx512:
      return "avx512";
    case SimdTarget::kAvx2:
      return "avx2";
    case SimdTarget::kSse4:
      return "sse4";
    case SimdTarget::kScalar:
      return "scalar";
  }
  return "unknown";
}

absl::StatusOr<SimdTarget> ParseSimdTarget(absl::string_view name) {
  for (SimdTarget t : kNamed) {
    if (SimdTargetName(t) == name) return t;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown SIMD target '", name, "'; expected one of ",
                   Names(std::vector<SimdTarget>(std::begin(kNamed), std::end(kNamed)))));
}

std::vector<SimdTarget> SupportedSimdTargets() {
  std::vector<SimdTarget> out;
  for (const TargetBits& t : kTargets) {
    if (CpuTargets() & t.bits) out.push_back(t.target);
  }
  return out;
}

absl::Status UseSimdTarget(SimdTarget target) {
  const int64_t cpu = CpuTargets();
  if (target == SimdTarget::kAuto) {
    hwy::SetSupportedTargetsForTest(0);
    return absl::OkStatus();
  }
  const int64_t bits = BitsOf(target);
  if ((cpu & bits) == 0) {
    return absl::FailedPreconditionError(absl::StrCat("this CPU cannot run SIMD target ",
                                                      SimdTargetName(target), "; it supports ",
                                                      Names(SupportedSimdTargets())));
  }
  // Highway's dispatch runs the best target of the mask: exactly this one.
  hwy::SetSupportedTargetsForTest(bits);
  return absl::OkStatus();
}

SimdTarget CurrentSimdTarget() {
  const int64_t active = hwy::SupportedTargets() & (HWY_TARGETS | kFallback);
  for (const TargetBits& t : kTargets) {
    if (active & t.bits) return t.target;
  }
  return SimdTarget::kScalar;
}

}  // namespace eddy

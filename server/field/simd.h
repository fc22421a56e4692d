// The SIMD instruction set the field kernels run on (fbm_kernels.h).
//
// The kernels are compiled once per target with Highway (foreach_target)
// and dispatched at run time: one portable binary runs AVX-512 code on
// AVX-512 machines and AVX2 or SSE4 code elsewhere. Every target gives the
// same bits as the scalar one, for float and double (no fused multiply-add,
// the same operations in the same order, exact floors), so a session's
// state_hash does not depend on the machine it runs on.
//
//   absl::StatusOr<SimdTarget> t = ParseSimdTarget("avx2");
//   absl::Status s = UseSimdTarget(*t);  // process-wide; at start-up
//   std::string name = SimdTargetName(CurrentSimdTarget());
//
// The choice is process-wide (Highway's dispatch is): make it before any
// kernel runs concurrently, e.g. at start-up or between tests.

#ifndef EDDY_SERVER_FIELD_SIMD_H_
#define EDDY_SERVER_FIELD_SIMD_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace eddy {

// kAuto is the best target the CPU supports; the others name one target.
// kAvx512Vbmi is AVX-512 with Ice Lake's additions (Highway's AVX3_DL: VBMI,
// VBMI2, VNNI, ...), whose byte permutes look the noise permutation up;
// kAvx512 is AVX-512 F/BW/DQ/VL (Skylake-SP). kScalar is Highway's portable
// fallback (HWY_SCALAR with GCC, HWY_EMU128 with clang: plain C++).
enum class SimdTarget { kAuto, kAvx512Vbmi, kAvx512, kAvx2, kSse4, kScalar };

// "auto", "avx512vbmi", "avx512", "avx2", "sse4", "scalar".
std::string SimdTargetName(SimdTarget target);

// The target of a name above, or INVALID_ARGUMENT listing the names.
absl::StatusOr<SimdTarget> ParseSimdTarget(absl::string_view name);

// The targets compiled into this binary that this CPU runs, best first,
// always ending with kScalar (never kAuto).
std::vector<SimdTarget> SupportedSimdTargets();

// Makes the kernels run on `target` (kAuto: the best supported) from now
// on. FAILED_PRECONDITION naming the CPU's targets if it cannot run it;
// then nothing changes.
absl::Status UseSimdTarget(SimdTarget target);

// The target the kernels run on now (never kAuto).
SimdTarget CurrentSimdTarget();

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_SIMD_H_

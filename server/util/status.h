// Status helpers missing from Abseil 20220623, and range checks whose
// messages name the field, its value and the allowed range.
//
//   EDDY_RETURN_IF_ERROR(ValidateFbmParams(p));
//   EDDY_ASSIGN_OR_RETURN(auto field, MakeField(config));
//   EDDY_RETURN_IF_ERROR(CheckRange("dt", dt, 0, 10, Interval::kOpenClosed));

#ifndef EDDY_SERVER_UTIL_STATUS_H_
#define EDDY_SERVER_UTIL_STATUS_H_

#include <cmath>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

#define EDDY_STATUS_CONCAT_INNER(a, b) a##b
#define EDDY_STATUS_CONCAT(a, b) EDDY_STATUS_CONCAT_INNER(a, b)

#define EDDY_RETURN_IF_ERROR(expr)               \
  do {                                           \
    const ::absl::Status eddy_status_ = (expr);  \
    if (!eddy_status_.ok()) return eddy_status_; \
  } while (false)

#define EDDY_ASSIGN_OR_RETURN(lhs, expr) \
  EDDY_ASSIGN_OR_RETURN_IMPL(EDDY_STATUS_CONCAT(eddy_statusor_, __LINE__), lhs, expr)
#define EDDY_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                               \
  if (!tmp.ok()) return tmp.status();              \
  lhs = std::move(tmp).value()

namespace eddy {

// Which ends of [lo, hi] are allowed.
enum class Interval { kClosed, kOpenClosed, kClosedOpen, kOpen };

// OK if `value` is finite and inside the interval; otherwise
// INVALID_ARGUMENT: "<name> = <value> is out of range (0, 10]".
inline absl::Status CheckRange(absl::string_view name, double value, double lo, double hi,
                               Interval interval = Interval::kClosed) {
  const bool open_lo = interval == Interval::kOpenClosed || interval == Interval::kOpen;
  const bool open_hi = interval == Interval::kClosedOpen || interval == Interval::kOpen;
  if (!std::isfinite(value)) {
    return absl::InvalidArgumentError(absl::StrCat(name, " = ", value, " must be finite"));
  }
  const bool ok = (open_lo ? value > lo : value >= lo) && (open_hi ? value < hi : value <= hi);
  if (ok) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(name, " = ", value, " is out of range ",
                                                 open_lo ? "(" : "[", lo, ", ", hi,
                                                 open_hi ? ")" : "]"));
}

// Integer variant: "<name> = <value> is out of range [lo, hi]".
inline absl::Status CheckIntRange(absl::string_view name, int64_t value, int64_t lo, int64_t hi) {
  if (value >= lo && value <= hi) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(name, " = ", value, " is out of range [", lo, ", ", hi, "]"));
}

}  // namespace eddy

#endif  // EDDY_SERVER_UTIL_STATUS_H_

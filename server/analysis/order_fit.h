// Observed orders of convergence you can trust: the rows of a step sweep
// classified into regimes, and a least-squares fit of log error on log h
// over the asymptotic ones, with a 95% confidence interval and r².
//
// Regimes, decided from the data (sorted from the coarsest h to the finest):
//  - round-off: at the fine end, where the error stops falling like the
//    method's order (the local slope from the next coarser row is below
//    half the nominal order) while it is within kRoundoffHeadroom of the
//    level accumulated rounding reaches, N·ε·scale (N steps, ε = 2^-52);
//    every finer row too. Also any error at or below kRoundingFloor·scale.
//  - asymptotic: the finest pair of rows above the floor, extended towards
//    coarser h while each pair's local slope stays within
//    max(0.15, 10%) of the median of the finest (up to three) local slopes;
//  - pre-asymptotic: the coarser rows before that run, whose error does not
//    follow the trend yet.
// Rows that are not usable (unstable, or an error that is not a positive
// finite number) get no regime.
//
// Example:
//   OrderFit fit = FitOrder(rows, /*nominal_order=*/4, /*scale=*/1);
//   if (fit.order) ... *fit.order, *fit.ci_low, *fit.ci_high, *fit.r2 ...

#ifndef EDDY_SERVER_ANALYSIS_ORDER_FIT_H_
#define EDDY_SERVER_ANALYSIS_ORDER_FIT_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace eddy {

enum class Regime { kNone, kPreAsymptotic, kAsymptotic, kRoundoff };

// "pre-asymptotic", "asymptotic", "round-off", "-" (kNone).
const char* RegimeName(Regime regime);

// Errors at or below this times the problem's scale are rounding whatever
// the local slope (absolute for the O(1) textbook problems).
inline constexpr double kRoundingFloor = 1e-13;
// A row is round-off only while its error is below this many times N·ε·scale
// (rounding accumulates like √N·ε to N·ε; the headroom keeps a flattening at
// large errors, which is pre-asymptotic behaviour, out of the floor).
inline constexpr double kRoundoffHeadroom = 1e4;

struct OrderFitRow {
  double h = 0;          // step size
  double error = 0;      // the error the order is read from
  int64_t steps = 0;     // steps taken (sets the rounding level)
  bool usable = false;   // stable, and error positive and finite
};

struct OrderFit {
  // Parallel to the input rows.
  std::vector<Regime> regimes;
  // Least-squares slope over the asymptotic rows (>= 2 with distinct h).
  std::optional<double> order;
  // Its 95% confidence interval (Student t, n - 2 degrees of freedom; none
  // with only 2 rows) and the fit's coefficient of determination.
  std::optional<double> ci_low, ci_high, r2;
  int rows_used = 0;
  // Why rows were dropped, e.g. "2 pre-asymptotic rows dropped (local slopes
  // 0.71, 0.86; the trend 0.99)"; empty when every usable row was used.
  std::string note;
};

// `nominal_order` > 0 (the method's p); `scale` > 0 (the solution's size:
// 1 for the textbook problems).
OrderFit FitOrder(const std::vector<OrderFitRow>& rows, int nominal_order, double scale);

// The 97.5% quantile of Student's t distribution with `dof` >= 1 degrees of
// freedom (the half-width factor of a 95% two-sided interval): a table to
// 30, the Cornish-Fisher expansion beyond (error < 1e-4).
double StudentT975(int dof);

// Least-squares fit of y on x: slope, its standard error (NaN with n = 2),
// and r². None if n < 2 or all x are equal.
struct LineFit {
  double slope = 0, intercept = 0, slope_stderr = 0, r2 = 0;
};
std::optional<LineFit> FitLine(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace eddy

#endif  // EDDY_SERVER_ANALYSIS_ORDER_FIT_H_

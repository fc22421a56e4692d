#include "server/analysis/order_fit.h"

#include <cmath>
#include <limits>
#include <vector>

#include "gtest/gtest.h"

namespace eddy {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

TEST(StudentT975, MatchesTablesAndTheNormalLimit) {
  EXPECT_NEAR(StudentT975(1), 12.706, 1e-3);
  EXPECT_NEAR(StudentT975(5), 2.571, 1e-3);
  EXPECT_NEAR(StudentT975(30), 2.042, 1e-3);
  // Beyond the table (reference values from any statistics package).
  EXPECT_NEAR(StudentT975(40), 2.0211, 1e-3);
  EXPECT_NEAR(StudentT975(60), 2.0003, 1e-3);
  EXPECT_NEAR(StudentT975(120), 1.9799, 1e-3);
  EXPECT_NEAR(StudentT975(100000), 1.95996, 1e-4);
  // Decreasing in the degrees of freedom, across the table's end too.
  for (int dof = 1; dof < 200; ++dof) EXPECT_GT(StudentT975(dof), StudentT975(dof + 1)) << dof;
  EXPECT_TRUE(std::isnan(StudentT975(0)));
}

TEST(FitLine, ExactLineHasZeroErrorAndUnitR2) {
  const std::vector<double> x = {0, 1, 2, 3}, y = {1, 3, 5, 7};
  const auto fit = FitLine(x, y);
  ASSERT_TRUE(fit.has_value());
  EXPECT_DOUBLE_EQ(fit->slope, 2);
  EXPECT_DOUBLE_EQ(fit->intercept, 1);
  EXPECT_NEAR(fit->slope_stderr, 0, 1e-15);
  EXPECT_DOUBLE_EQ(fit->r2, 1);
  EXPECT_FALSE(FitLine({1}, {2}).has_value());
  EXPECT_FALSE(FitLine({1, 1}, {2, 3}).has_value());
  EXPECT_TRUE(std::isnan(FitLine({0, 1}, {0, 2})->slope_stderr));  // no residual dof
}

TEST(FitLine, StandardErrorMatchesTheClosedForm) {
  // y = x + e with residuals +d, -d, -d, +d on x = 0..3: SSE = 4 d²,
  // Sxx = 5, so se(slope) = sqrt(4 d² / 2 / 5); the slope stays 1 (the
  // residuals weighted by x - 1.5 sum to 0).
  const double d = 0.1;
  const auto fit = FitLine({0, 1, 2, 3}, {0 + d, 1 - d, 2 - d, 3 + d});
  ASSERT_TRUE(fit.has_value());
  EXPECT_NEAR(fit->slope, 1, 1e-15);
  EXPECT_NEAR(fit->slope_stderr, std::sqrt(4 * d * d / 2 / 5), 1e-15);
  // SST = Sxx + SSE (the residuals are orthogonal to the line) = 5 + 4 d².
  EXPECT_NEAR(fit->r2, 1 - 4 * d * d / (5 + 4 * d * d), 1e-12);
}

// Rows e(h) = C h^p at h = 2^-k.
std::vector<OrderFitRow> PowerLaw(double c, double p, int first, int last, int64_t steps0) {
  std::vector<OrderFitRow> rows;
  for (int k = first; k <= last; ++k) {
    const double h = std::ldexp(1.0, -k);
    rows.push_back({h, c * std::pow(h, p), steps0 << (k - first), true});
  }
  return rows;
}

TEST(FitOrder, CleanPowerLawIsAllAsymptoticWithATightInterval) {
  const OrderFit fit = FitOrder(PowerLaw(3, 2, 2, 9, 4), 2, 1);
  ASSERT_TRUE(fit.order.has_value());
  EXPECT_NEAR(*fit.order, 2, 1e-12);
  EXPECT_NEAR(*fit.r2, 1, 1e-12);
  EXPECT_NEAR(*fit.ci_low, 2, 1e-9);
  EXPECT_NEAR(*fit.ci_high, 2, 1e-9);
  EXPECT_EQ(fit.rows_used, 8);
  for (Regime r : fit.regimes) EXPECT_EQ(r, Regime::kAsymptotic);
  EXPECT_EQ(fit.note, "");
}

TEST(FitOrder, CoarseRowsOffTheTrendArePreAsymptotic) {
  // h^2 except at h = 1/2 and 1/4, whose errors are off the trend.
  std::vector<OrderFitRow> rows = PowerLaw(1, 2, 1, 9, 2);
  rows[0].error = 1.0;   // local slope to the next: log2(1 / 0.3) = 1.74
  rows[1].error = 0.3;   // 0.3 -> 1/64: log2(19.2) = 4.26
  const OrderFit fit = FitOrder(rows, 2, 1);
  EXPECT_EQ(fit.regimes[0], Regime::kPreAsymptotic);
  EXPECT_EQ(fit.regimes[1], Regime::kPreAsymptotic);
  for (size_t i = 2; i < rows.size(); ++i) EXPECT_EQ(fit.regimes[i], Regime::kAsymptotic) << i;
  EXPECT_NEAR(*fit.order, 2, 1e-12);
  EXPECT_EQ(fit.rows_used, 7);
  EXPECT_NE(fit.note.find("2 pre-asymptotic row(s) dropped"), std::string::npos) << fit.note;
}

TEST(FitOrder, ErrorThatStopsFallingNearRoundingIsTheRoundoffFloor) {
  // Fourth order down to 2.3e-10, then at the rounding level 200 N·ε
  // (N = 2048..8192 steps: 9e-11..3.6e-10), which no longer falls.
  std::vector<OrderFitRow> rows = PowerLaw(1, 4, 2, 8, 16);  // h^4 from 6e-3 to 2.3e-10
  for (int k = 0; k < 3; ++k) {
    const int64_t steps = rows.back().steps * 2;
    rows.push_back({rows.back().h / 2, 200 * static_cast<double>(steps) * kEps, steps, true});
  }
  const OrderFit fit = FitOrder(rows, 4, 1);
  for (size_t i = 0; i + 3 < rows.size(); ++i) EXPECT_EQ(fit.regimes[i], Regime::kAsymptotic) << i;
  for (size_t i = rows.size() - 3; i < rows.size(); ++i) {
    EXPECT_EQ(fit.regimes[i], Regime::kRoundoff) << i;
  }
  EXPECT_NEAR(*fit.order, 4, 1e-9);
  EXPECT_NE(fit.note.find("3 round-off row(s) dropped"), std::string::npos) << fit.note;
}

TEST(FitOrder, AFlatteningAtLargeErrorsIsNotRoundoff) {
  // The error stalls at 1e-2 between two rows (a pre-asymptotic hump),
  // far above any rounding level: it must not end the sweep.
  std::vector<OrderFitRow> rows = PowerLaw(1, 1, 1, 10, 8);
  rows[1].error = rows[0].error;  // slope 0 between the first two rows
  const OrderFit fit = FitOrder(rows, 1, 1);
  for (Regime r : fit.regimes) EXPECT_NE(r, Regime::kRoundoff);
  EXPECT_EQ(fit.regimes[0], Regime::kPreAsymptotic);
  EXPECT_NEAR(*fit.order, 1, 1e-12);
}

TEST(FitOrder, ErrorsAtTheAbsoluteFloorAreRoundoffAndScaleWithTheProblem) {
  std::vector<OrderFitRow> rows = PowerLaw(1e-10, 2, 1, 5, 8);  // 2.5e-11 .. 1e-13
  OrderFit fit = FitOrder(rows, 2, 1);
  EXPECT_EQ(fit.regimes.back(), Regime::kRoundoff);  // 9.8e-14 <= 1e-13
  // On a problem of size 1000 the floor is 1e-10: everything is rounding.
  fit = FitOrder(rows, 2, 1000);
  for (Regime r : fit.regimes) EXPECT_EQ(r, Regime::kRoundoff);
  EXPECT_FALSE(fit.order.has_value());
}

TEST(FitOrder, UnsettledSlopesFitEveryRowAndSaySo) {
  std::vector<OrderFitRow> rows = PowerLaw(1, 3, 1, 8, 8);
  // Alternating constants: local slopes swing between ~1.4 and ~4.6.
  for (size_t i = 0; i < rows.size(); i += 2) rows[i].error *= 3;
  const OrderFit fit = FitOrder(rows, 4, 1);
  for (Regime r : fit.regimes) EXPECT_EQ(r, Regime::kAsymptotic);
  EXPECT_EQ(fit.rows_used, 8);
  EXPECT_LT(*fit.r2, 1);
  EXPECT_GT(*fit.ci_high - *fit.ci_low, 0.1);
  EXPECT_NE(fit.note.find("do not settle"), std::string::npos) << fit.note;
}

TEST(FitOrder, UnusableRowsGetNoRegimeAndTwoRowsGiveNoInterval) {
  std::vector<OrderFitRow> rows = PowerLaw(1, 1, 1, 3, 4);
  rows[0].usable = false;  // an unstable row
  OrderFit fit = FitOrder(rows, 1, 1);
  EXPECT_EQ(fit.regimes[0], Regime::kNone);
  EXPECT_EQ(fit.rows_used, 2);
  EXPECT_NEAR(*fit.order, 1, 1e-12);
  EXPECT_FALSE(fit.ci_low.has_value());
  EXPECT_FALSE(fit.ci_high.has_value());
  rows[1].error = std::numeric_limits<double>::quiet_NaN();
  fit = FitOrder(rows, 1, 1);
  EXPECT_EQ(fit.regimes[1], Regime::kNone);
  EXPECT_FALSE(fit.order.has_value());
}

}  // namespace
}  // namespace eddy

#include "server/analysis/order_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace eddy {

const char* RegimeName(Regime regime) {
  switch (regime) {
    case Regime::kPreAsymptotic:
      return "pre-asymptotic";
    case Regime::kAsymptotic:
      return "asymptotic";
    case Regime::kRoundoff:
      return "round-off";
    case Regime::kNone:
      break;
  }
  return "-";
}

double StudentT975(int dof) {
  // t_{0.975, ν} for ν = 1..30 (any statistics table).
  static constexpr double kTable[30] = {
      12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281,
      2.2010,  2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860,
      2.0796,  2.0739, 2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423};
  if (dof < 1) return std::numeric_limits<double>::quiet_NaN();
  if (dof <= 30) return kTable[dof - 1];
  // Cornish-Fisher expansion around the normal quantile z (Abramowitz &
  // Stegun 26.7.5).
  const double z = 1.959963984540054;
  const double n = dof;
  const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4 * n) + (5 * z5 + 16 * z3 + 3 * z) / (96 * n * n) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * n * n * n);
}

std::optional<LineFit> FitLine(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = x.size();
  if (n < 2 || y.size() != n) return std::nullopt;
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(n);
  const double my = std::accumulate(y.begin(), y.end(), 0.0) / static_cast<double>(n);
  double sxx = 0, sxy = 0, syy = 0;
  for (size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (!(sxx > 0)) return std::nullopt;
  LineFit fit;
  fit.slope = sxy / sxx;
  fit.intercept = my - fit.slope * mx;
  double sse = 0;
  for (size_t i = 0; i < n; ++i) {
    const double r = y[i] - (fit.intercept + fit.slope * x[i]);
    sse += r * r;
  }
  fit.r2 = syy > 0 ? std::max(0.0, 1 - sse / syy) : 1.0;
  fit.slope_stderr = n > 2 ? std::sqrt(sse / static_cast<double>(n - 2) / sxx)
                           : std::numeric_limits<double>::quiet_NaN();
  return fit;
}

namespace {

// The slope of log error on log h between two rows.
double LocalSlope(const OrderFitRow& coarse, const OrderFitRow& fine) {
  return std::log(coarse.error / fine.error) / std::log(coarse.h / fine.h);
}

std::string Slopes(const std::vector<double>& slopes) {
  return absl::StrJoin(slopes, ", ", [](std::string* out, double s) {
    absl::StrAppend(out, absl::StrFormat("%.2f", s));
  });
}

}  // namespace

OrderFit FitOrder(const std::vector<OrderFitRow>& rows, int nominal_order, double scale) {
  OrderFit fit;
  fit.regimes.assign(rows.size(), Regime::kNone);
  // The usable rows, coarsest first (equal h: the order given).
  std::vector<size_t> order;
  for (size_t i = 0; i < rows.size(); ++i) {
    const OrderFitRow& r = rows[i];
    if (r.usable && r.h > 0 && std::isfinite(r.h) && r.error > 0 && std::isfinite(r.error)) {
      order.push_back(i);
    }
  }
  std::stable_sort(order.begin(), order.end(),
                   [&rows](size_t a, size_t b) { return rows[a].h > rows[b].h; });

  // Round-off: from the coarse end, the first row at the rounding floor, or
  // whose error stopped falling like the order while near the rounding
  // level, and every finer row.
  const double eps = std::numeric_limits<double>::epsilon();
  size_t floor_begin = order.size();
  for (size_t k = 0; k < order.size(); ++k) {
    const OrderFitRow& r = rows[order[k]];
    const bool at_floor = r.error <= kRoundingFloor * scale;
    bool flattened = false;
    if (k > 0) {
      const OrderFitRow& coarser = rows[order[k - 1]];
      flattened = coarser.h > r.h && LocalSlope(coarser, r) < 0.5 * nominal_order &&
                  r.error <= kRoundoffHeadroom * static_cast<double>(r.steps) * eps * scale;
    }
    if (at_floor || flattened) {
      floor_begin = k;
      break;
    }
  }
  std::vector<double> floor_errors;
  int below_floor = 0;
  for (size_t k = floor_begin; k < order.size(); ++k) {
    fit.regimes[order[k]] = Regime::kRoundoff;
    floor_errors.push_back(rows[order[k]].error);
    if (rows[order[k]].error <= kRoundingFloor * scale) ++below_floor;
  }

  // Distinct h above the floor (a repeated h adds no slope information
  // between the pair; keep the first of each).
  std::vector<size_t> above;
  for (size_t k = 0; k < floor_begin; ++k) {
    if (above.empty() || rows[order[k]].h < rows[above.back()].h) above.push_back(order[k]);
  }
  std::vector<std::string> notes;
  if (above.size() >= 2) {
    std::vector<double> slopes;
    for (size_t k = 0; k + 1 < above.size(); ++k) {
      slopes.push_back(LocalSlope(rows[above[k]], rows[above[k + 1]]));
    }
    // The trend: the median of the finest (up to 3) local slopes.
    std::vector<double> finest(slopes.end() - std::min<size_t>(3, slopes.size()), slopes.end());
    std::sort(finest.begin(), finest.end());
    const size_t m = finest.size();
    const double trend = m % 2 == 1 ? finest[m / 2] : 0.5 * (finest[m / 2 - 1] + finest[m / 2]);
    const double tolerance = std::max(0.15, 0.1 * std::abs(trend));
    // From the finest pair towards coarser h while the slopes follow the
    // trend. When the finest pairs are off it (the local slopes do not
    // settle, e.g. a field whose derivatives jump), no run is asymptotic
    // by this test: every row above the floor is fitted, and the interval
    // and r² show the scatter.
    // "Off it": either of the finest two slopes (an alternating sequence
    // has its median on one of them).
    size_t begin = 0;
    const size_t n = slopes.size();
    const bool settled = std::abs(slopes[n - 1] - trend) <= tolerance &&
                         (n < 2 || std::abs(slopes[n - 2] - trend) <= tolerance);
    if (settled) {
      begin = n - 1;
      while (begin > 0 && std::abs(slopes[begin - 1] - trend) <= tolerance) --begin;
    } else {
      notes.push_back(absl::StrFormat(
          "the local slopes do not settle (%s): every row above the round-off floor is fitted",
          Slopes(slopes)));
    }
    std::vector<double> x, y, dropped_slopes;
    for (size_t k = 0; k < above.size(); ++k) {
      const size_t i = above[k];
      if (k < begin) {
        fit.regimes[i] = Regime::kPreAsymptotic;
        dropped_slopes.push_back(slopes[k]);
      } else {
        fit.regimes[i] = Regime::kAsymptotic;
        x.push_back(std::log(rows[i].h));
        y.push_back(std::log(rows[i].error));
      }
    }
    // Rows with a repeated h: the regime of their twin.
    for (size_t k = 0; k < floor_begin; ++k) {
      const size_t i = order[k];
      if (fit.regimes[i] != Regime::kNone) continue;
      for (size_t j : above) {
        if (rows[j].h == rows[i].h) fit.regimes[i] = fit.regimes[j];
      }
    }
    if (std::optional<LineFit> line = FitLine(x, y)) {
      fit.order = line->slope;
      fit.r2 = line->r2;
      fit.rows_used = static_cast<int>(x.size());
      if (x.size() > 2) {
        const double half = StudentT975(static_cast<int>(x.size()) - 2) * line->slope_stderr;
        fit.ci_low = line->slope - half;
        fit.ci_high = line->slope + half;
      }
    }
    if (!dropped_slopes.empty()) {
      notes.push_back(absl::StrFormat(
          "%d pre-asymptotic row(s) dropped (local slopes %s; the trend %.2f)",
          dropped_slopes.size(), Slopes(dropped_slopes), trend));
    }
  } else if (above.size() == 1) {
    fit.regimes[above[0]] = Regime::kAsymptotic;
  }
  if (!floor_errors.empty()) {
    const auto [lo, hi] = std::minmax_element(floor_errors.begin(), floor_errors.end());
    const int flattened = static_cast<int>(floor_errors.size()) - below_floor;
    notes.push_back(absl::StrFormat(
        "%d round-off row(s) dropped (error %.1e to %.1e: %s)", floor_errors.size(), *lo, *hi,
        below_floor == 0
            ? absl::StrFormat("no longer falling like h^%d, at the level of accumulated rounding",
                              nominal_order)
        : flattened == 0
            ? absl::StrFormat("at or below the rounding floor %g", kRoundingFloor * scale)
            : absl::StrFormat("from where the error stopped falling like h^%d near the rounding "
                              "level, or at or below the floor %g",
                              nominal_order, kRoundingFloor * scale)));
  }
  fit.note = absl::StrJoin(notes, "; ");
  return fit;
}

}  // namespace eddy

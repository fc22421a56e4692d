#include "server/sim/density.h"

#include <algorithm>
#include <cmath>

#include "server/util/check.h"

namespace eddy {
namespace {

// The per-axis cell of coordinate v: floor((v − min) · scale) with the max
// face in the last cell; -1 outside [min, max] (NaN too).
inline int64_t AxisCell(double v, double min, double max, double scale, int n) {
  if (!(v >= min && v <= max)) return -1;
  const int64_t j = static_cast<int64_t>((v - min) * scale);
  return j < n ? j : n - 1;
}

// The row-major cell of the point whose coordinate on axis k is coord(k),
// axis 0 fastest; -1 outside the closed box. `scale[k]` = n / (max − min).
template <typename Coord>
inline int64_t CellOf(const DensityGrid& g, const std::array<double, 3>& scale, Coord coord) {
  int64_t cell = 0;
  int64_t place = 1;
  for (int k = 0; k < g.dimension; ++k) {
    const int64_t j = AxisCell(coord(k), g.min[k], g.max[k], scale[k], g.cells_per_axis);
    if (j < 0) return -1;
    cell += j * place;
    place *= g.cells_per_axis;
  }
  return cell;
}

std::array<double, 3> Scales(const DensityGrid& g) {
  std::array<double, 3> scale = {0, 0, 0};
  for (int k = 0; k < g.dimension; ++k) scale[k] = g.cells_per_axis / (g.max[k] - g.min[k]);
  return scale;
}

template <typename T>
double DensityCvOf(const DensityGrid& g, size_t count, const std::array<const T*, 3>& axes,
                   std::vector<uint32_t>* counts) {
  counts->assign(g.CellCount(), 0);
  const std::array<double, 3> scale = Scales(g);
  uint32_t* const c = counts->data();
  for (size_t i = 0; i < count; ++i) {
    const int64_t cell =
        CellOf(g, scale, [&axes, i](int k) { return static_cast<double>(axes[k][i]); });
    if (cell >= 0) ++c[cell];
  }
  return CountsCv(*counts);
}

}  // namespace

DensityGrid DensityGrid::ForBox(int dimension, const std::array<double, 3>& min,
                                const std::array<double, 3>& max) {
  EDDY_DCHECK(dimension == 2 || dimension == 3);
  DensityGrid g;
  g.dimension = dimension;
  g.cells_per_axis = dimension == 2 ? kDensityCellsPerAxis2 : kDensityCellsPerAxis3;
  g.min = min;
  g.max = max;
  for (int k = 0; k < dimension; ++k) EDDY_DCHECK_LT(min[k], max[k]);
  return g;
}

size_t DensityGrid::CellCount() const {
  size_t m = 1;
  for (int k = 0; k < dimension; ++k) m *= static_cast<size_t>(cells_per_axis);
  return m;
}

int64_t DensityGrid::CellIndex(const std::array<double, 3>& x) const {
  return CellOf(*this, Scales(*this), [&x](int k) { return x[k]; });
}

double DensityCv(const DensityGrid& grid, size_t count, const std::array<const float*, 3>& axes,
                 std::vector<uint32_t>* counts) {
  return DensityCvOf(grid, count, axes, counts);
}

double DensityCv(const DensityGrid& grid, size_t count, const std::array<const double*, 3>& axes,
                 std::vector<uint32_t>* counts) {
  return DensityCvOf(grid, count, axes, counts);
}

double CountsCv(const std::vector<uint32_t>& counts) {
  if (counts.empty()) return 0;
  // Two passes in a fixed order: the mean, then the squared deviations
  // (exact for equal counts, where one pass's Σc² − S²/M would cancel).
  double sum = 0;
  for (uint32_t c : counts) sum += c;
  if (sum == 0) return 0;
  const double m = static_cast<double>(counts.size());
  const double mean = sum / m;
  double squares = 0;
  for (uint32_t c : counts) squares += (c - mean) * (c - mean);
  return std::sqrt(squares / m) / mean;
}

}  // namespace eddy

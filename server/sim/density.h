// Density CV: how unevenly particles fill their domain box, as the
// coefficient of variation of particle counts over a regular grid of cells.
//
// The grid divides the domain box into kDensityCellsPerAxis2 = 64 cells per
// axis in 2D and kDensityCellsPerAxis3 = 16 in 3D: M = 4096 cells either
// way. With c_j the number of particles in cell j and S = Σ c_j the
// particles inside the box,
//
//   mean = S / M,   stddev = sqrt(Σ (c_j − mean)² / M)   (population),
//   CV   = stddev / mean.
//
// Cells. Particle x is in cell j_k = floor((x_k − min_k) · n / (max_k −
// min_k)) on each axis k (evaluated in double), so a point on an interior
// cell face belongs to the cell above it, and the box's max face belongs to
// the last cell (j_k = n − 1). A particle outside the closed box on any axis
// (or with a non-finite coordinate) is counted in no cell, and the mean is
// over the particles inside: the CV describes how the box is filled, not
// how many left it. With no particle inside the box the CV is 0.
//
// Reference levels (to compare a measurement with):
//   every cell holds the same count:    CV = 0;
//   all particles in one cell:          CV = sqrt(M − 1) (= 63.99 for 4096);
//   N particles uniformly at random (a Poisson, strictly multinomial, count
//   per cell): E[Σ (c_j − mean)²] = N (1 − 1/M), so
//     E[CV²] = (M / N) (1 − 1/M),   CV ≈ sqrt(M / N)
//   (1.0 for 4096 particles, 0.2 for 102400). A divergence-free flow keeps
//   a uniform density uniform, so curl noise stays at this level when the
//   particles fill the whole box and the box adds no sinks (closed, or
//   periodic with a side that is a period of the field; a periodic wrap
//   of unrelated flow clumps at the faces); a flow that converges into
//   sinks (a plain noise vector field) clumps and raises it.
//
// Cost: one pass over the particles (O(N)) and one over the M cells; no
// allocation beyond the caller's `counts`, which is reused.
//
// Example:
//   DensityGrid grid = DensityGrid::ForBox(3, domain_min, domain_max);
//   std::vector<uint32_t> counts;  // kept between calls
//   double cv = DensityCv(grid, n, {x.data(), y.data(), z.data()}, &counts);

#ifndef EDDY_SERVER_SIM_DENSITY_H_
#define EDDY_SERVER_SIM_DENSITY_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace eddy {

inline constexpr int kDensityCellsPerAxis2 = 64;  // 2D: 64 x 64 = 4096 cells
inline constexpr int kDensityCellsPerAxis3 = 16;  // 3D: 16^3 = 4096 cells

// The cells a DensityCv counts in: `cells_per_axis` per used axis of the
// box [min, max].
struct DensityGrid {
  int dimension = 3;
  int cells_per_axis = kDensityCellsPerAxis3;
  std::array<double, 3> min = {0, 0, 0};
  std::array<double, 3> max = {1, 1, 1};

  // The grid of `dimension` (2 or 3) over a box. REQUIRES: min < max on
  // each used axis.
  static DensityGrid ForBox(int dimension, const std::array<double, 3>& min,
                            const std::array<double, 3>& max);

  // M: cells_per_axis^dimension.
  size_t CellCount() const;

  // The cell of point x (axes 0..dimension-1 used), row-major with axis 0
  // fastest; -1 if the point is outside the closed box (see above).
  int64_t CellIndex(const std::array<double, 3>& x) const;
};

// The CV of the particle counts per cell of `grid` (see above) for `count`
// particles whose coordinate on axis k is axes[k][i]. *counts is resized to
// grid.CellCount() and holds the counts on return.
// REQUIRES: axes[k] has `count` entries for k < grid.dimension.
double DensityCv(const DensityGrid& grid, size_t count, const std::array<const float*, 3>& axes,
                 std::vector<uint32_t>* counts);
double DensityCv(const DensityGrid& grid, size_t count, const std::array<const double*, 3>& axes,
                 std::vector<uint32_t>* counts);

// The CV of given per-cell counts: stddev / mean (population), 0 when they
// sum to 0.
double CountsCv(const std::vector<uint32_t>& counts);

}  // namespace eddy

#endif  // EDDY_SERVER_SIM_DENSITY_H_

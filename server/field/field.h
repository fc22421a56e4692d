// VelocityField: the interface every velocity field implements (curl noise,
// analytic fields, sums), in 2D or 3D, over float or double.
//
// A field is immutable after construction and safe to evaluate from many
// threads at once. Positions are in world units, time in seconds, velocity
// in world units per second.
//
// Example:
//   std::unique_ptr<VelocityField<float, 3>> f = ...;
//   glm::vec3 v = f->Velocity(glm::vec3(0.5f), /*t=*/0.0f);

#ifndef EDDY_SERVER_FIELD_FIELD_H_
#define EDDY_SERVER_FIELD_FIELD_H_

#include <array>
#include <cstddef>

#include "glm/glm.hpp"
#include "server/util/check.h"

namespace eddy {

// A structure-of-arrays view of `size` points: axis[k][i] is coordinate k of
// point i. The view does not own the arrays.
template <typename T, int D>
struct ConstSoaView {
  std::array<const T*, D> axis;
  size_t size = 0;
};
template <typename T, int D>
struct SoaView {
  std::array<T*, D> axis;
  size_t size = 0;
};

template <typename T, int D>
class VelocityField {
 public:
  using Vec = glm::vec<D, T>;
  // Jacobian convention: GLM matrices are column-major, and column j holds
  // ∂v/∂x_j, i.e. jacobian[j][i] = ∂v_i/∂x_j, so jacobian * dx ≈ dv.
  using Mat = glm::mat<D, D, T>;

  virtual ~VelocityField() = default;

  // Velocity at position x and time t.
  virtual Vec Velocity(const Vec& x, T t) const = 0;

  // Velocity at (x, t); writes the exact Jacobian ∂v/∂x to *jacobian.
  // REQUIRES: jacobian != nullptr.
  virtual Vec VelocityJacobian(const Vec& x, T t, Mat* jacobian) const = 0;

  // Velocity of many points at one time: v.axis[k][i] = Velocity(x_i, t)[k].
  // The default loops over Velocity(); fields override it with kernels that
  // amortise set-up across points (curl noise: the SIMD kernels). Results
  // equal Velocity() per point exactly.
  // REQUIRES: v.size == x.size; the arrays of v do not alias those of x.
  virtual void VelocityBatch(const ConstSoaView<T, D>& x, T t, const SoaView<T, D>& v) const {
    EDDY_DCHECK_EQ(v.size, x.size);
    for (size_t i = 0; i < x.size; ++i) {
      Vec p;
      for (int k = 0; k < D; ++k) p[k] = x.axis[k][i];
      const Vec u = Velocity(p, t);
      for (int k = 0; k < D; ++k) v.axis[k][i] = u[k];
    }
  }

  // Velocity and Jacobian of many points at one time: v as VelocityBatch,
  // and jacobian[i] the Jacobian at point i as VelocityJacobian writes it.
  // The default loops over VelocityJacobian; results equal it per point.
  // REQUIRES: v.size == x.size; jacobian holds x.size matrices; the arrays
  // of v do not alias those of x.
  virtual void VelocityJacobianBatch(const ConstSoaView<T, D>& x, T t, const SoaView<T, D>& v,
                                     Mat* jacobian) const {
    EDDY_DCHECK_EQ(v.size, x.size);
    for (size_t i = 0; i < x.size; ++i) {
      Vec p;
      for (int k = 0; k < D; ++k) p[k] = x.axis[k][i];
      const Vec u = VelocityJacobian(p, t, &jacobian[i]);
      for (int k = 0; k < D; ++k) v.axis[k][i] = u[k];
    }
  }

  // True if the field changes with time (so integrators must pass t).
  virtual bool TimeDependent() const { return false; }
};

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_FIELD_H_

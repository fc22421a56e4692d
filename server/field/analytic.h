// Analytic velocity fields: uniform flow, rigid rotation about a centre (the
// circle test), a point vortex (a line vortex in 3D), and sums of fields
// (e.g. curl noise + uniform wind = a plume).
//
// Each analytic field writes its formula once, over a generic scalar S; the
// exact Jacobian comes from evaluating that formula on jets.

#ifndef EDDY_SERVER_FIELD_ANALYTIC_H_
#define EDDY_SERVER_FIELD_ANALYTIC_H_

#include <array>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "server/field/field.h"
#include "server/field/jet.h"

namespace eddy {

// Implements VelocityField from Derived::Eval<S>(x, t) -> std::array<S, D>.
template <typename Derived, typename T, int D>
class FormulaField : public VelocityField<T, D> {
 public:
  using Vec = glm::vec<D, T>;
  using Mat = glm::mat<D, D, T>;

  Vec Velocity(const Vec& x, T t) const override {
    std::array<T, D> xs;
    for (int k = 0; k < D; ++k) xs[k] = x[k];
    const std::array<T, D> v = static_cast<const Derived*>(this)->template Eval<T>(xs, t);
    Vec out;
    for (int k = 0; k < D; ++k) out[k] = v[k];
    return out;
  }

  Vec VelocityJacobian(const Vec& x, T t, Mat* jacobian) const override {
    using J1 = Jet1<T, D>;
    std::array<J1, D> xs;
    for (int k = 0; k < D; ++k) xs[k] = J1::Variable(x[k], k);
    const std::array<J1, D> v = static_cast<const Derived*>(this)->template Eval<J1>(xs, t);
    Vec out;
    for (int i = 0; i < D; ++i) {
      out[i] = v[i].v;
      for (int j = 0; j < D; ++j) (*jacobian)[j][i] = v[i].d[j];
    }
    return out;
  }
};

// v(x) = u, constant.
template <typename T, int D>
class UniformField final : public FormulaField<UniformField<T, D>, T, D> {
 public:
  explicit UniformField(const glm::vec<D, T>& velocity) : u_(velocity) {}
  template <typename S>
  std::array<S, D> Eval(const std::array<S, D>& /*x*/, T /*t*/) const {
    std::array<S, D> v;
    for (int k = 0; k < D; ++k) v[k] = S(u_[k]);
    return v;
  }

 private:
  glm::vec<D, T> u_;
};

// Rigid rotation at `rate` rad/s about `center` (3D: about the unit `axis`
// through it): v = ω × (x − c). Every orbit is a circle of period 2π/rate.
template <typename T, int D>
class RotationField final : public FormulaField<RotationField<T, D>, T, D> {
 public:
  RotationField(const glm::vec<D, T>& center, const glm::vec<3, T>& axis, T rate)
      : c_(center), w_(glm::normalize(axis) * rate) {}
  template <typename S>
  std::array<S, D> Eval(const std::array<S, D>& x, T /*t*/) const {
    if constexpr (D == 2) {
      return {(x[1] - c_[1]) * (-w_.z), (x[0] - c_[0]) * w_.z};
    } else {
      const S r0 = x[0] - c_[0], r1 = x[1] - c_[1], r2 = x[2] - c_[2];
      return {r2 * w_.y - r1 * w_.z, r0 * w_.z - r2 * w_.x, r1 * w_.x - r0 * w_.y};
    }
  }

 private:
  glm::vec<D, T> c_;
  glm::vec<3, T> w_;  // angular velocity vector; in 2D only w_.z is used
};

// A point vortex of circulation Γ (world units^2/s) at `center` with a
// regularising core of radius ε (a line vortex along `axis` in 3D):
//   v = Γ / (2π) · a × r⊥ / (|r⊥|² + ε²),
// r⊥ the offset from the vortex line. Tangential speed Γ/(2πr) for r ≫ ε.
template <typename T, int D>
class PointVortexField final : public FormulaField<PointVortexField<T, D>, T, D> {
 public:
  PointVortexField(const glm::vec<D, T>& center, const glm::vec<3, T>& axis, T circulation,
                   T core_radius)
      : c_(center),
        a_(glm::normalize(axis)),
        k_(circulation / T(2 * 3.14159265358979323846)),
        eps2_(core_radius * core_radius) {}
  template <typename S>
  std::array<S, D> Eval(const std::array<S, D>& x, T /*t*/) const {
    if constexpr (D == 2) {
      const S r0 = x[0] - c_[0], r1 = x[1] - c_[1];
      const S scale = Reciprocal(r0 * r0 + r1 * r1 + eps2_) * k_;
      return {-r1 * scale, r0 * scale};
    } else {
      S r[3] = {x[0] - c_[0], x[1] - c_[1], x[2] - c_[2]};
      const S along = r[0] * a_.x + r[1] * a_.y + r[2] * a_.z;
      for (int k = 0; k < 3; ++k) r[k] = r[k] - along * a_[k];
      const S scale = Reciprocal(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + eps2_) * k_;
      return {(r[2] * a_.y - r[1] * a_.z) * scale, (r[0] * a_.z - r[2] * a_.x) * scale,
              (r[1] * a_.x - r[0] * a_.y) * scale};
    }
  }

 private:
  glm::vec<D, T> c_;
  glm::vec<3, T> a_;
  T k_, eps2_;
};

// The sum of several fields (owned).
template <typename T, int D>
class SumField final : public VelocityField<T, D> {
 public:
  using Vec = glm::vec<D, T>;
  using Mat = glm::mat<D, D, T>;

  explicit SumField(std::vector<std::unique_ptr<VelocityField<T, D>>> terms)
      : terms_(std::move(terms)) {}

  Vec Velocity(const Vec& x, T t) const override {
    Vec v(T(0));
    for (const auto& f : terms_) v += f->Velocity(x, t);
    return v;
  }
  Vec VelocityJacobian(const Vec& x, T t, Mat* jacobian) const override {
    Vec v(T(0));
    *jacobian = Mat(T(0));
    for (const auto& f : terms_) {
      Mat j;
      v += f->VelocityJacobian(x, t, &j);
      *jacobian += j;
    }
    return v;
  }
  void VelocityBatch(const ConstSoaView<T, D>& x, T t, const SoaView<T, D>& v) const override {
    // Accumulate term by term so each term's own batch kernel is used.
    std::vector<T> scratch(x.size * D);
    SoaView<T, D> part;
    part.size = x.size;
    for (int k = 0; k < D; ++k) part.axis[k] = scratch.data() + k * x.size;
    for (size_t n = 0; n < terms_.size(); ++n) {
      terms_[n]->VelocityBatch(x, t, n == 0 ? v : part);
      if (n == 0) continue;
      for (int k = 0; k < D; ++k) {
        for (size_t i = 0; i < x.size; ++i) v.axis[k][i] += part.axis[k][i];
      }
    }
    if (terms_.empty()) {
      for (int k = 0; k < D; ++k) std::fill(v.axis[k], v.axis[k] + x.size, T(0));
    }
  }
  bool TimeDependent() const override {
    for (const auto& f : terms_) {
      if (f->TimeDependent()) return true;
    }
    return false;
  }

 private:
  std::vector<std::unique_ptr<VelocityField<T, D>>> terms_;
};

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_ANALYTIC_H_

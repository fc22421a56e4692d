#include "client/view/trails.h"

#include <cmath>

namespace eddy::view {

void TrailHistory::Clear() {
  filled_ = 0;
  head_ = 0;
  particles_ = 0;
  stride_ = 0;
  positions_.clear();
  speeds_.clear();
}

void TrailHistory::Push(const Frame& frame) {
  if (frame.count() != particles_ || frame.stride != stride_) {
    Clear();
    particles_ = frame.count();
    stride_ = frame.stride;
    positions_.assign(particles_ * length_ * 3, 0.0f);
    speeds_.assign(particles_ * length_, 0.0f);
    head_ = length_ - 1;
  }
  head_ = (head_ + 1) % length_;
  for (size_t i = 0; i < particles_; ++i) {
    const size_t slot = i * length_ + head_;
    positions_[slot * 3 + 0] = frame.positions[i * 3 + 0];
    positions_[slot * 3 + 1] = frame.positions[i * 3 + 1];
    positions_[slot * 3 + 2] = frame.positions[i * 3 + 2];
    speeds_[slot] = frame.speed.empty() ? 0.0f : frame.speed[i];
  }
  if (filled_ < length_) ++filled_;
}

const float* TrailHistory::Position(size_t i, int age) const {
  return &positions_[Slot(i, age) * 3];
}

float TrailHistory::Speed(size_t i, int age) const { return speeds_[Slot(i, age)]; }

bool IsContinuous(const float* a, const float* b, const Frame& frame) {
  for (int k = 0; k < 3; ++k) {
    const float half_extent = 0.5f * (frame.bounds_max[k] - frame.bounds_min[k]);
    if (half_extent > 0 && std::fabs(b[k] - a[k]) > half_extent) return false;
  }
  return true;
}

}  // namespace eddy::view

// TrailHistory: the last K positions (and speeds) of each displayed
// particle, for drawing short fading trails. Particle i of a frame is
// session particle i * stride, so the history restarts whenever the count
// or stride of the frames changes (the particles would not correspond).

#ifndef EDDY_CLIENT_VIEW_TRAILS_H_
#define EDDY_CLIENT_VIEW_TRAILS_H_

#include <cstdint>
#include <vector>

#include "client/view/frame.h"

namespace eddy::view {

class TrailHistory {
 public:
  // REQUIRES: length >= 2.
  explicit TrailHistory(int length) : length_(length) {}

  // Appends `frame` as the newest position of every particle.
  void Push(const Frame& frame);
  void Clear();

  int length() const { return length_; }
  int filled() const { return filled_; }  // positions held per particle, <= length
  size_t particles() const { return particles_; }

  // Position and speed of particle i, `age` frames ago (0 = newest).
  // REQUIRES: i < particles(), age < filled().
  const float* Position(size_t i, int age) const;
  float Speed(size_t i, int age) const;

 private:
  size_t Slot(size_t i, int age) const {
    const int k = (head_ - age + length_) % length_;
    return i * length_ + k;
  }

  int length_;
  int filled_ = 0;
  int head_ = 0;  // slot of the newest position
  size_t particles_ = 0;
  uint64_t stride_ = 0;
  std::vector<float> positions_;  // particles * length * 3
  std::vector<float> speeds_;     // particles * length
};

// True if a trail segment from a to b should be drawn: false when the
// particle jumped (wrapped through a periodic domain or was re-emitted),
// i.e. it moved more than half the bounds extent along any axis.
bool IsContinuous(const float* a, const float* b, const Frame& frame);

}  // namespace eddy::view

#endif  // EDDY_CLIENT_VIEW_TRAILS_H_

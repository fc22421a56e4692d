// The permutation of 0..255 that hashes gradient-noise lattice points
// (Perlin, "Improving Noise", SIGGRAPH 2002), chosen by a 64-bit seed, and
// the seeds of decorrelated noise channels.
//
//   const Permutation p(seed);
//   int h = p[p[X] + Y];  // X, Y in 0..255
//
// Everything here is a pure function of the seed, reproducible by any client
// from this comment alone (SplitMix64 is specified in server/util/rng.h).

#ifndef EDDY_SERVER_FIELD_PERMUTATION_H_
#define EDDY_SERVER_FIELD_PERMUTATION_H_

#include <array>
#include <cstdint>

namespace eddy {

// Permutation: a permutation of 0..255, stored twice (512 entries) so that
// hashes of the form p[p[X] + Y] need no wrapping. Immutable; thread-safe.
//
// Seed 0: Ken Perlin's reference table (ImprovedNoise.java), so seed-0 3D
// noise equals his reference implementation.
// Seed s != 0: start from the identity 0..255 and, with one generator
// SplitMix64 rng(s), for i = 255 down to 1 swap entry i with entry
// rng.Next() % (i + 1) (Fisher-Yates).
class Permutation {
 public:
  explicit Permutation(uint64_t seed);

  // REQUIRES: 0 <= i < 512.
  int operator[](int i) const { return p_[i]; }
  uint64_t seed() const { return seed_; }

  // Pairs for the SIMD kernels' gathers: pairs()[i] = p[i] | p[i + 1] << 8
  // (i + 1 taken mod 512), so one 32-bit load yields both corners of an
  // axis. REQUIRES: 0 <= i < 512.
  const int32_t* pairs() const { return pairs_.data(); }

  // The table as bytes, p[0..511] (the second half repeats the first): for
  // kernels that look the table up by byte permutes.
  const uint8_t* bytes() const { return p_.data(); }

  // ChannelSeed: the seed of noise channel `channel` derived from `seed`,
  // for fields that need several decorrelated noises from one seed:
  //   ChannelSeed(seed, 0) = seed
  //   ChannelSeed(seed, c) = SplitMix64(seed ^ (c * 0xD1B54A32D192ED03)).Next()
  //                          for c > 0 (product and xor mod 2^64).
  // 3D curl noise of seed s builds component k = 0, 1, 2 of its vector
  // potential on Permutation(ChannelSeed(s, k)); 2D curl noise and the
  // sampled noises use Permutation(s) itself.
  // REQUIRES: channel >= 0.
  static uint64_t ChannelSeed(uint64_t seed, int channel);

 private:
  uint64_t seed_;
  std::array<uint8_t, 512> p_;
  std::array<int32_t, 512> pairs_;
};

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_PERMUTATION_H_

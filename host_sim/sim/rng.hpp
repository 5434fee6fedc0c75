// A small, portable, seedable random generator for the simulator and the
// study: the same seed gives the same numbers on every platform and
// standard library (std::normal_distribution and friends are
// implementation-defined, so they are not used).
//   splitmix64  seeds and derives one independent seed per run: run i of
//               a study with seed S uses derive_seed(S, i), so its numbers
//               do not depend on which thread runs it or in which order.
//   xoshiro256** the stream itself.
#pragma once

#include <cmath>
#include <cstdint>

namespace ftsmc::sim {

inline uint64_t splitmix64(uint64_t& x) {
  uint64_t z = (x += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Seed of run `index` in a study seeded with `seed`.
inline uint64_t derive_seed(uint64_t seed, uint64_t index) {
  uint64_t x = seed ^ 0x5851f42d4c957f2dull;
  const uint64_t a = splitmix64(x);
  uint64_t y = a ^ (index * 0xd1b54a32d192ed03ull + 0x2545f4914f6cdd1dull);
  return splitmix64(y);
}

class Rng {
 public:
  explicit Rng(uint64_t seed) {
    uint64_t x = seed;
    for (auto& w : s_) w = splitmix64(x);
  }
  uint64_t next() {
    const uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }
  // Uniform in [0, 1), 53 bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Integer in [0, n).
  uint32_t below(uint32_t n) { return static_cast<uint32_t>(uniform() * n); }
  // Standard normal (Box-Muller, one value per call; the pair's second
  // value is dropped so that the stream position is simple to reason about).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]: log() is finite
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace ftsmc::sim

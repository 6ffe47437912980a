// Counter-based random numbers for the simulator: every draw is a hash of
// (seed, stream, indices), so results do not depend on evaluation order.
#pragma once

#include <cmath>
#include <cstdint>

namespace vsn {
namespace sim {

// Streams: one per kind of draw, so adding a draw of one kind never shifts
// another.
enum Stream : uint64_t {
  kStreamMotion = 1,
  kStreamNoise = 2,
  kStreamDrop = 3,
  kStreamSpurious = 4,
  kStreamFrameDrop = 5,
  kStreamJitter = 6,
  kStreamLatency = 7,
  kStreamClock = 8,
  kStreamPreset = 9,
  kStreamRender = 10,
  kStreamNet = 11,
  kStreamMisplace = 12,
  kStreamIntrinsics = 13,
  kStreamPoints = 14,
  kStreamPointNoise = 15,
  kStreamCameraMotion = 16,
};

inline uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

inline uint64_t Hash(uint64_t seed, uint64_t stream, uint64_t a = 0, uint64_t b = 0,
                     uint64_t c = 0) {
  uint64_t h = SplitMix64(seed ^ 0x6a09e667f3bcc909ULL);
  h = SplitMix64(h ^ stream);
  h = SplitMix64(h ^ a);
  h = SplitMix64(h ^ b);
  return SplitMix64(h ^ c);
}

// A small sequential generator (splitmix64 sequence) seeded from a Hash().
class Rng {
 public:
  explicit Rng(uint64_t state) : state_(state) {}
  uint64_t Next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Standard normal (Box-Muller; the pair's second value serves the next call).
  double Gaussian() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * M_PI * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * M_PI * u2);
  }
  // Poisson (Knuth; small means only, capped at 1000).
  int Poisson(double mean) {
    if (!(mean > 0)) return 0;
    const double l = std::exp(-mean);
    int k = 0;
    double p = 1.0;
    do {
      ++k;
      p *= Uniform();
    } while (p > l && k < 1000);
    return k - 1;
  }

 private:
  uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

}  // namespace sim
}  // namespace vsn

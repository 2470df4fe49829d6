#pragma once
// Seeded randomness for the simulator. The distributions are our own, not
// <random>'s: std::uniform_real_distribution and std::normal_distribution are
// not specified bit for bit, so libstdc++ and libc++ would give different scenes
// from the same seed. SplitMix64 (Steele et al. 2014) is small, fast and passes
// BigCrush; the same seed gives the same scene on every standard library (given
// the same libm: Box-Muller and the geometry call std::log, std::cos, std::exp).
#include <cmath>
#include <cstdint>

namespace umwelt::sim {

// One SplitMix64 step: also used to derive independent seeds (per tile, per patch).
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
constexpr std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream) {
  return splitmix64(seed ^ splitmix64(stream + 0x632be59bd9b4e019ull));
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {  // SplitMix64: a Weyl sequence through the finaliser
    s_ += 0x9e3779b97f4a7c15ull;
    return splitmix64(s_);
  }
  // [0, 1) with 53 random bits.
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // An integer in [0, n) (n > 0); the modulo bias is below 2^-40 for the n used here.
  std::uint64_t below(std::uint64_t n) { return next() % n; }
  bool chance(double p) { return uniform() < p; }
  // Standard normal by Box-Muller (one value per call; simple, and deterministic).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  double normal(double mean, double sigma) { return mean + sigma * normal(); }
  double exponential(double rate) { return -std::log(1.0 - uniform()) / rate; }
  // Poisson count by inversion (mean up to a few thousand: products would underflow,
  // so above 30 a rounded normal approximation is used).
  std::uint64_t poisson(double mean) {
    if (mean > 30) {
      const double v = std::floor(normal(mean, std::sqrt(mean)) + 0.5);
      return v < 0 ? 0 : std::uint64_t(v);
    }
    const double l = std::exp(-mean);
    std::uint64_t k = 0;
    double p = uniform();
    while (p > l) {
      ++k;
      p *= uniform();
    }
    return k;
  }

 private:
  std::uint64_t s_;
};

// Perlin-like smooth value noise (a smoothstep between hashed lattice values).
// Smooth value noise in [-1, 1] on an integer lattice hashed with the seed.
inline double lattice(std::uint64_t seed, std::int64_t i, std::int64_t j) {
  const std::uint64_t h = splitmix64(seed ^ splitmix64(std::uint64_t(i) * 0x9e3779b97f4a7c15ull ^ std::uint64_t(j)));
  return double(h >> 11) * 0x1.0p-52 - 1.0;
}
inline double value_noise(std::uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto i = std::int64_t(fx), j = std::int64_t(fy);
  double u = x - fx, v = y - fy;
  u = u * u * (3 - 2 * u);
  v = v * v * (3 - 2 * v);
  const double a = lattice(seed, i, j), b = lattice(seed, i + 1, j);
  const double c = lattice(seed, i, j + 1), d = lattice(seed, i + 1, j + 1);
  return (a + (b - a) * u) + ((c + (d - c) * u) - (a + (b - a) * u)) * v;
}

}  // namespace umwelt::sim

#pragma once
// The simulator's own pseudo-random numbers. Same seed → same world and same sensor streams, bit for bit
// (issue 5): std:: distributions are implementation-defined (libstdc++ and libc++ give different normals),
// so every draw goes through SplitMix64 and hand-written transforms instead.
#include <cmath>
#include <cstdint>

namespace wiln::sim {

// SplitMix64 (Steele, Lea, Flood 2014): tiny state, passes BigCrush, and ideal for deriving independent
// sub-streams from (seed, stream id), which is how each world layer and each sensor gets its own generator
// (adding a tree must not change the IMU noise).
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) : state_(seed) {}
  Rng(std::uint64_t seed, std::uint64_t stream) : state_(mix(seed ^ mix(stream + 0x632BE59BD9B4E019ull))) {}

  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    return mix_(z);
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n).
  std::uint64_t below(std::uint64_t n) { return n == 0 ? 0 : next() % n; }
  // Standard normal by Box–Muller (both values used).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * M_PI * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * M_PI * u2);
  }
  double normal(double mean, double sd) { return mean + sd * normal(); }

  static std::uint64_t mix(std::uint64_t z) { return mix_(z + 0x9E3779B97F4A7C15ull); }

 private:
  static std::uint64_t mix_(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

// Stateless hash of integer coordinates to [0, 1): for lattice noise, where the value at a lattice point must
// not depend on the order in which points are visited.
inline double hash01(std::uint64_t seed, std::int64_t i, std::int64_t j) {
  std::uint64_t h = Rng::mix(seed ^ Rng::mix(static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                                             static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4Full));
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

// Stream ids: one generator per world layer and per sensor.
namespace stream {
inline constexpr std::uint64_t kTerrain = 1, kPaths = 2, kForest = 3, kUndergrowth = 4, kStructures = 5,
                               kSnow = 6, kLidar = 10, kImu = 11, kWheels = 12, kGnss = 13, kVehicle = 14,
                               kWeather = 15, kOperator = 16, kAccumulation = 17, kMovers = 18;
}

}  // namespace wiln::sim

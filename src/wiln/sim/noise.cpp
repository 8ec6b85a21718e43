#include "wiln/sim/noise.hpp"

#include <cmath>

#include "wiln/sim/rng.hpp"

namespace wiln::sim {

double value_noise(std::uint64_t seed, double x, double y, double scale) {
  const double u = x / scale, v = y / scale;
  const double fu = std::floor(u), fv = std::floor(v);
  const auto i = static_cast<std::int64_t>(fu), j = static_cast<std::int64_t>(fv);
  double tu = u - fu, tv = v - fv;
  tu = tu * tu * (3 - 2 * tu);  // smoothstep: C1 across cells, so slopes have no creases
  tv = tv * tv * (3 - 2 * tv);
  const double a = hash01(seed, i, j), b = hash01(seed, i + 1, j);
  const double c = hash01(seed, i, j + 1), d = hash01(seed, i + 1, j + 1);
  const double val = (a + (b - a) * tu) + ((c + (d - c) * tu) - (a + (b - a) * tu)) * tv;
  return 2.0 * val - 1.0;
}

double fractal_noise(std::uint64_t seed, double x, double y, double scale, int octaves) {
  double sum = 0, amp = 1, norm = 0;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * value_noise(seed + static_cast<std::uint64_t>(o) * 7919u, x, y, scale);
    norm += amp;
    amp *= 0.5;
    scale *= 0.5;
  }
  return sum / norm;
}

}  // namespace wiln::sim

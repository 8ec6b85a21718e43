// Settled snow at teach time: deeper in the open, shallower under canopy (interception), packed on trails
// (a snowmobile compacted A and B before the experiments, §4.3), plowed in the garage area, none on water.
#include <algorithm>
#include <cmath>

#include "wiln/sim/noise.hpp"
#include "wiln/sim/rng.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {

bool plowed(const World& w, const Eigen::Vector2d& p) {
  const Eigen::Vector2d g = w.paths.place("garage").position;
  const double d = (p - g).norm();
  if (d < 40) return true;
  if (d < 90) {
    const auto cor = w.paths.corridor(p);
    return cor.edge_distance < 0 && cor.kind == PathKind::Road;
  }
  return false;
}

void generate_snow(World& w) {
  const WorldConfig& c = w.config;
  const std::uint64_t s = Rng::mix(w.seed ^ stream::kSnow);
  w.snow = Grid(w.bare.origin(), w.bare.resolution(), w.bare.nx(), w.bare.ny());
  for (int j = 0; j < w.snow.ny(); ++j)
    for (int i = 0; i < w.snow.nx(); ++i) {
      const Eigen::Vector2d p = w.snow.node(i, j);
      const double canopy = w.canopy.sample(p);
      const double slope = w.bare.gradient(p).norm();
      double d = c.snow_depth * (1.0 + 0.2 * fractal_noise(s, p.x(), p.y(), 25, 3));
      d *= 1.0 - (1.0 - c.snow_under_canopy) * canopy;
      d *= std::clamp(1.0 - slope, 0.3, 1.0);  // wind and sloughing thin the snow on steep ground
      const auto cor = w.paths.corridor(p);
      if (cor.edge_distance < 0) d *= c.trail_compaction;
      if (plowed(w, p)) d = std::min(d, 0.05);
      w.snow.at(i, j) = static_cast<float>(std::max(0.0, d));
    }
  // No snow on running water: the river channel floor (below the banks) stays bare.
  const River& r = w.paths.river;
  const Grid dist = river_distance(w.snow, r, r.width);
  for (int j = 0; j < w.snow.ny(); ++j)
    for (int i = 0; i < w.snow.nx(); ++i)
      if (dist.at(i, j) < r.width / 2 + 0.5) w.snow.at(i, j) = 0;
}

}  // namespace wiln::sim

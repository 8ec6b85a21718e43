#pragma once
// Weather (§5.3, §6.2): precipitation as spurious near-range lidar returns whose density follows the
// intensity (no effect on the map itself), and snow accumulation between runs, which changes the world
// unevenly — the effect the report found to matter.
#include <cstdint>
#include <optional>

#include "wiln/sim/rng.hpp"
#include "wiln/sim/sim_config.hpp"

namespace wiln::sim {

struct World;

class Precipitation {
 public:
  explicit Precipitation(const WeatherConfig& c);
  bool active() const { return lambda_ > 0; }
  // A particle return along a ray whose surface hit is at `surface_range` (inf = none): its range and
  // intensity, or nothing. Particles are a Poisson field of density λ ∝ intensity along the ray; a particle
  // at range r is detected with probability min(1, (r0 / r)²) (a flake returns little light).
  struct Return {
    float range;
    float intensity;
  };
  std::optional<Return> sample(Rng& rng, float surface_range) const;
  double lambda() const { return lambda_; }

 private:
  double lambda_ = 0;        // particles per metre of ray that could return
  double max_range_ = 20;
  double r0_ = 3.0;          // full-detection range, m
  float intensity_lo_ = 0, intensity_hi_ = 0;
};

// The world N days after the teach run with snowfall between (§5.3, §6.2): fresh snow raises the ground
// unevenly (more on open flat ground and roofs, little under dense canopy, none on water or trunks),
// plowing keeps the garage yard clear and builds snowbanks at its edges, wind drifts change the slope near
// the cabin (Fig. 16), and the garage area changes (a parked truck, moved concrete blocks: §5.3 R14, §6.5).
// Deterministic in (world, days, config).
void apply_accumulation(World& w, double days, const WeatherConfig& c);

}  // namespace wiln::sim

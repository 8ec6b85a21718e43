#include "wiln/sim/weather.hpp"

#include <algorithm>
#include <cmath>

#include "wiln/sim/noise.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {

Precipitation::Precipitation(const WeatherConfig& c) : max_range_(c.particle_max_range) {
  // Cross-section per mm/h: snowflakes are large and many (≈ 0.5 % of rays return at 1.5 mm/h within
  // 20 m, the order seen in snowfall lidar datasets), raindrops smaller, drizzle smaller still.
  double k = 0;
  if (c.precipitation == "snowfall") k = 5.5e-4, intensity_lo_ = 4, intensity_hi_ = 40;
  if (c.precipitation == "rain") k = 1.5e-4, intensity_lo_ = 1, intensity_hi_ = 12;
  if (c.precipitation == "drizzle") k = 0.8e-4, intensity_lo_ = 1, intensity_hi_ = 8;
  lambda_ = k * c.intensity;
}

std::optional<Precipitation::Return> Precipitation::sample(Rng& rng, float surface_range) const {
  if (lambda_ <= 0) return std::nullopt;
  double u = rng.uniform();
  if (u <= 0) u = 1e-300;
  const double r = -std::log(u) / lambda_;
  const double accept = rng.uniform();
  if (r >= max_range_ || r >= surface_range || r < 0.3) return std::nullopt;
  if (accept > std::min(1.0, (r0_ / r) * (r0_ / r))) return std::nullopt;
  return Return{static_cast<float>(r), static_cast<float>(intensity_lo_ + (intensity_hi_ - intensity_lo_) * rng.uniform())};
}

void apply_accumulation(World& w, double days, const WeatherConfig& c) {
  if (days <= 0) return;
  const std::uint64_t s = Rng::mix(w.seed ^ stream::kAccumulation ^ static_cast<std::uint64_t>(days * 1000));
  const Eigen::Vector2d garage = w.paths.place("garage").position;
  const Eigen::Vector2d cabin = w.paths.place("cabin").position;
  const Grid water = river_distance(w.snow, w.paths.river, w.paths.river.width);
  const double fresh_open = c.accumulation_per_day * days;
  for (int j = 0; j < w.snow.ny(); ++j)
    for (int i = 0; i < w.snow.nx(); ++i) {
      const Eigen::Vector2d p = w.snow.node(i, j);
      if (water.at(i, j) < w.paths.river.width / 2 + 0.5) continue;  // running water: melts (§6.2)
      const double canopy = w.canopy.sample(p);
      const double slope = w.bare.gradient(p).norm();
      // Fresh snow: interception under dense canopy, sloughing on slopes, drift variability (±40 %).
      double add = fresh_open * (1 - 0.85 * canopy) * std::clamp(1 - slope / 0.6, 0.2, 1.0);
      add *= 0.6 + 0.8 * (0.5 + 0.5 * fractal_noise(s, p.x(), p.y(), 12, 2));
      const double dg = (p - garage).norm();
      if (dg < 110) {
        if (plowed(w, p)) {
          add = 0;
        } else {
          // Snowbanks where the plow pushed the snow: just outside the plowed edge (§5.3).
          double near = 0;
          for (int k = 0; k < 8; ++k) {
            const double a = k * M_PI / 4;
            for (double rr : {1.5, 3.0})
              if (plowed(w, p + rr * Eigen::Vector2d(std::cos(a), std::sin(a)))) near = std::max(near, rr == 1.5 ? 1.0 : 0.6);
          }
          add += near * c.plow_bank_per_day * days;
        }
      }
      // Wind drift on one side of the cabin clearing: the terrain steepness there changes (Fig. 16).
      const Eigen::Vector2d dc = p - cabin;
      const double rc = dc.norm();
      if (rc < 50) {
        const double side = 0.5 + 0.5 * dc.dot(Eigen::Vector2d(0.8, -0.6)) / std::max(rc, 1.0);
        add += c.cabin_drift_per_day * days * (1 - rc / 50) * side * 2.0;
      }
      w.snow.at(i, j) += static_cast<float>(add);
    }
  // Roofs keep everything that falls on them (§6.2); trunks and crowns shed it (no change).
  for (Building& b : w.buildings)
    if (b.name != "bridge" && b.name.rfind("block", 0) != 0) b.roof_snow += fresh_open;
  // Garage area changes between runs: moved concrete blocks (§6.5) and a truck parked by the garage (R14).
  Rng r(s, 1);
  for (Building& b : w.buildings)
    if (b.name.rfind("block", 0) == 0) {
      b.base.x() += r.uniform(-1.5, 1.5);
      b.base.y() += r.uniform(-1.0, 1.0);
      b.yaw += r.uniform(-0.4, 0.4);
    }
  Building truck;
  truck.name = "truck";
  truck.material = Material::Vehicle;
  truck.length = 6.5;
  truck.width = 2.4;
  truck.height = 2.6;
  truck.yaw = 0.3;
  truck.base = Eigen::Vector3d(garage.x() + 18, garage.y() + 16, w.surface.sample(garage + Eigen::Vector2d(18, 16)));
  w.buildings.push_back(truck);
  w.days_after = days;
  w.finalize();
}

}  // namespace wiln::sim

#include "wiln/sim/weather.hpp"

#include <Eigen/Geometry>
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

namespace {

// Fraction of the fresh snow a conifer crown catches (the ground under full canopy gets 1 − this, below).
constexpr double kInterception = 0.85;

Eigen::Vector3f centroid(const TriangleMesh& m, std::size_t tri) {
  const auto& t = m.triangles[tri];
  return (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0f;
}

// Snow load on the forest (§5.3: overlap drops on the Trails; §6.2: "deep woods suffer", while snow on trees
// is limited before it falls off). A crown's load saturates at its capacity (Hedstrom & Pomeroy 1998). Under
// load each branch bends down about its root on the trunk, like a loaded cantilever: a needle clump at
// distance r along a branch of length L rotates by θ = load · droop · r / L. Under elastic similarity
// (McMahon 1973: branch diameter ∝ length^1.5) a loaded branch's tip angle does not depend on its length,
// so every branch tip droops by the same angle (stiffness varies ±40 % per branch); the crown's outline
// sinks and narrows. Snow lumps lie flat on a fraction of the loaded clumps, closing gaps and facing up.
// Shrubs are pressed towards the snow surface; whatever sinks below the (raised) surface is buried. Walls
// and trunks do not move. Every per-clump draw is a hash of (seed, tree, clump): independent of visiting
// order, so deterministic. The droop (25°) is an engineering estimate, not a measurement (docs/sim.md).
void load_vegetation(World& w, double fresh_open, const WeatherConfig& c, std::uint64_t seed) {
  const double load = 1.0 - std::exp(-kInterception * fresh_open / c.crown_snow_capacity);
  const double droop = c.branch_droop_deg * M_PI / 180.0;
  if (load <= 0) return;
  for (std::size_t k = 0; k < w.trees.size(); ++k) {
    const Tree& t = w.trees[k];
    const Eigen::Vector2f axis_xy = t.position.cast<float>();
    for (std::uint32_t q = t.crown_first; q < t.crown_first + t.crown_count; ++q) {
      const Eigen::Vector3f cen = centroid(w.crowns, q);
      const Eigen::Vector2f radial = cen.head<2>() - axis_xy;
      const float rad = radial.norm();
      const double h1 = hash01(seed ^ 0xB1, static_cast<std::int64_t>(k), q);
      const double h2 = hash01(seed ^ 0xB2, static_cast<std::int64_t>(k), q);
      Eigen::Vector3f moved = cen;
      if (rad > 0.05f && droop > 0) {
        // The branch holding this clump reaches the cone's surface at this height: length R·(1 − f).
        const double f = std::clamp((cen.z() - t.base_z - t.crown_base) / std::max(0.1f, t.height - t.crown_base), 0.0f, 1.0f);
        const double branch = std::max(0.2, t.crown_radius * (1.0 - f));
        const double theta = load * droop * std::min(1.0, rad / branch) * (0.6 + 0.8 * h1);
        // Rotation about the horizontal tangent (ẑ × r̂) through the branch root: +θ sends r̂ towards −ẑ.
        const Eigen::Vector3f tangent(-radial.y() / rad, radial.x() / rad, 0);
        const Eigen::Vector3f pivot(axis_xy.x(), axis_xy.y(), cen.z());
        const Eigen::Matrix3f R = Eigen::AngleAxisf(static_cast<float>(theta), tangent).toRotationMatrix();
        for (std::uint32_t v : w.crowns.triangles[q]) w.crowns.vertices[v] = pivot + R * (w.crowns.vertices[v] - pivot);
        moved = pivot + R * (cen - pivot);
      }
      if (h2 < c.crown_snow_cover * load) {
        // A lump as wide as the clump, lying nearly flat (±0.4 rad) just on top of it.
        const float size = (w.crowns.vertices[w.crowns.triangles[q][0]] - moved).norm() *
                           static_cast<float>(0.8 + 0.4 * hash01(seed ^ 0xB3, static_cast<std::int64_t>(k), q));
        const double a0 = 2 * M_PI * hash01(seed ^ 0xB4, static_cast<std::int64_t>(k), q);
        const double tilt = 0.4 * (2 * h1 - 1);
        const Eigen::Vector3f u(static_cast<float>(std::cos(a0)), static_cast<float>(std::sin(a0)), 0);
        const Eigen::Vector3f v = Eigen::AngleAxisf(static_cast<float>(tilt), u).toRotationMatrix() *
                                  Eigen::Vector3f(-u.y(), u.x(), 0);
        const Eigen::Vector3f centre = moved + Eigen::Vector3f(0, 0, 0.06f);
        auto corner = [&](float a) { return centre + size * (std::cos(a) * u + std::sin(a) * v); };
        w.crown_snow.add_triangle(corner(0.0f), corner(2.1f), corner(4.2f));
      }
    }
  }
  // Shrubs at the trail edges get the open snowfall: pressed down towards the raised snow surface.
  const double shrub_load = 1.0 - std::exp(-fresh_open / c.crown_snow_capacity);
  const double keep = 1.0 - c.shrub_flatten * shrub_load;
  for (std::size_t q = 0; q < std::min(w.shrub_triangles, w.undergrowth.size()); ++q) {
    const Eigen::Vector3f cen = centroid(w.undergrowth, q);
    const Eigen::Vector2d p = cen.head<2>().cast<double>();
    const auto surf = static_cast<float>(w.bare.sample(p) + w.snow.sample(p));
    if (cen.z() <= surf) continue;  // already buried
    for (std::uint32_t v : w.undergrowth.triangles[q]) {
      Eigen::Vector3f& x = w.undergrowth.vertices[v];
      x.z() = surf + static_cast<float>(keep) * (x.z() - surf);
    }
  }
}

}  // namespace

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
      double add = fresh_open * (1 - kInterception * canopy) * std::clamp(1 - slope / 0.6, 0.2, 1.0);
      add *= 0.6 + 0.8 * (0.5 + 0.5 * fractal_noise(s, p.x(), p.y(), 12, 2));
      const double dg = (p - garage).norm();
      // Plowing is site activity, not snowfall (§5.3: "intermittent snow plowing operations" made the garage's
      // overlap fall progressively over the week): without site_changes (run R9, right after the snowfall)
      // the fresh snow lies on the yard as it fell and no bank has grown.
      if (c.site_changes && dg < 110) {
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
  // Crowns catch what the ground under them missed; branches bend, shrubs are pressed down.
  load_vegetation(w, fresh_open, c, s);
  // Roofs keep everything that falls on them (§6.2); trunks shed it (no change).
  for (Building& b : w.buildings)
    if (b.name != "bridge" && b.name.rfind("block", 0) != 0) b.roof_snow += fresh_open;
  // Garage area changes between runs that snow did not cause (with the plowing above): moved concrete blocks
  // (§6.5) and a truck parked by the garage (R14). Optional (site_changes) so that a snow-only world (R9) can be
  // compared.
  if (c.site_changes) {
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
  }
  w.days_after = days;
  w.finalize();
}

}  // namespace wiln::sim

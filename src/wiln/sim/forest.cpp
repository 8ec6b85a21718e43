// Boreal forest (§4.3, §6.1): dense conifers whose trunks are cylinders and whose crowns are irregular
// clouds of small needle-clump triangles — a lidar "cannot distinguish single branches, the trees resemble
// large blobs of randomly distributed points" (§6.1). Undergrowth lines the trails; the swamp on path B has
// low brush rows across the direction of travel (§5.2, which is why registration is better constrained there).
#include <algorithm>
#include <cmath>

#include "wiln/sim/noise.hpp"
#include "wiln/sim/rng.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {
namespace {

Eigen::Vector3f random_unit(Rng& r) {
  const double z = r.uniform(-1, 1), a = r.uniform(0, 2 * M_PI), s = std::sqrt(1 - z * z);
  return Eigen::Vector3f(static_cast<float>(s * std::cos(a)), static_cast<float>(s * std::sin(a)),
                         static_cast<float>(z));
}

// One needle clump: a triangle of size `size` centred at c, randomly oriented.
void clump(TriangleMesh& m, Rng& r, const Eigen::Vector3f& c, double size) {
  const Eigen::Vector3f n = random_unit(r);
  Eigen::Vector3f u = n.cross(std::abs(n.z()) < 0.9f ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f::UnitX()).normalized();
  const Eigen::Vector3f v = n.cross(u);
  const auto s = static_cast<float>(size);
  const float a0 = static_cast<float>(r.uniform(0, 2 * M_PI));
  auto corner = [&](float a) { return c + s * (std::cos(a) * u + std::sin(a) * v); };
  m.add_triangle(corner(a0), corner(a0 + 2.1f), corner(a0 + 4.2f));
}

double distance_to_polyline(const std::vector<Eigen::Vector2d>& pts, const Eigen::Vector2d& p) {
  double d2 = 1e18;
  for (size_t k = 0; k + 1 < pts.size(); ++k) {
    const Eigen::Vector2d a = pts[k], d = pts[k + 1] - a;
    const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
    d2 = std::min(d2, (a + t * d - p).squaredNorm());
  }
  return std::sqrt(d2);
}

}  // namespace

void generate_forest(World& w) {
  const WorldConfig& c = w.config;
  Rng rng(w.seed, stream::kForest);
  const std::uint64_t dseed = Rng::mix(w.seed ^ 0xF0);
  const PathNetwork& net = w.paths;
  const Eigen::Vector2d garage = net.place("garage").position, cabin = net.place("cabin").position;
  const Eigen::Vector2d gazebo = net.place("gazebo").position;
  const Eigen::Vector2d swamp = net.place("swamp").position;

  // Jittered grid: one candidate per cell of the densest stand, kept with probability density / max.
  const double dmax = std::max(1e-6, c.tree_density * 1.5);
  const double cell = 1.0 / std::sqrt(dmax);
  const Eigen::Vector2d lo = w.bare.origin(), hi = w.bare.max_corner();
  for (double y = lo.y(); y < hi.y(); y += cell)
    for (double x = lo.x(); x < hi.x(); x += cell) {
      const Eigen::Vector2d p(x + rng.uniform(0, cell), y + rng.uniform(0, cell));
      const double keep = rng.uniform();
      const double hr = rng.uniform(), rr = rng.uniform(), cb = rng.uniform(), cr = rng.uniform();
      const auto cor = net.corridor(p);
      if (cor.edge_distance > c.forest_band) continue;
      if ((p - garage).norm() < 55 || (p - cabin).norm() < 24 || (p - gazebo).norm() < 16) continue;  // clearings
      double density = c.tree_density * (0.75 + 0.5 * (0.5 + 0.5 * fractal_noise(dseed, p.x(), p.y(), 80, 2)));
      // Path C's surroundings are "considerably more open" (§5.2, Fig. 10).
      if (cor.kind == PathKind::Road && cor.edge_distance < 40) density *= 0.35;
      const bool in_swamp = (p - swamp).norm() < 70;
      if (in_swamp) density *= 0.25;
      if (keep * dmax > density) continue;
      const double height = in_swamp ? 3 + 3 * hr : c.tree_height_min + (c.tree_height_max - c.tree_height_min) * hr;
      Tree t;
      t.position = p;
      t.height = static_cast<float>(height);
      t.trunk_radius = static_cast<float>(0.06 + 0.011 * height * (0.7 + 0.6 * rr));
      if (cor.edge_distance < c.trail_clearance + t.trunk_radius) continue;
      if (distance_to_polyline(net.river.points, p) < net.river.width / 2 + 1.5) continue;
      t.crown_base = static_cast<float>(0.4 + 2.0 * cb);
      t.crown_radius = static_cast<float>(height * (0.10 + 0.08 * cr));
      t.base_z = static_cast<float>(w.bare.sample(p) - 0.2);
      w.trees.push_back(t);
    }

  // Geometry: trunk prism + crown clumps (more clumps low in the cone, where the crown is widest).
  w.canopy = Grid(w.bare.origin(), 4.0, static_cast<int>((hi.x() - lo.x()) / 4.0) + 2,
                  static_cast<int>((hi.y() - lo.y()) / 4.0) + 2);
  for (Tree& t : w.trees) {
    const Eigen::Vector3d base(t.position.x(), t.position.y(), t.base_z);
    add_cylinder(w.trunks, base, t.trunk_radius, t.height, 6);
    const double ch = t.height - t.crown_base, R = t.crown_radius;
    const double volume = M_PI * R * R * ch / 3.0;
    const int n = std::clamp(static_cast<int>(volume * 0.9), 20, 90);
    t.crown_first = static_cast<std::uint32_t>(w.crowns.size());
    t.crown_count = static_cast<std::uint32_t>(n);
    for (int k = 0; k < n; ++k) {
      const double f = 1.0 - std::cbrt(rng.uniform());  // height fraction, denser low
      const double rad = R * (1.0 - f) * std::sqrt(rng.uniform()), a = rng.uniform(0, 2 * M_PI);
      const Eigen::Vector3d q = base + Eigen::Vector3d(rad * std::cos(a), rad * std::sin(a), t.crown_base + f * ch);
      clump(w.crowns, rng, q.cast<float>(), rng.uniform(0.3, 0.6));
    }
    // Canopy cover: the crown disc, 1 at the trunk fading to 0 at its edge.
    const int r = static_cast<int>(std::ceil(R / 4.0)) + 1;
    const Eigen::Vector2d g = (t.position - w.canopy.origin()) / 4.0;
    for (int dj = -r; dj <= r; ++dj)
      for (int di = -r; di <= r; ++di) {
        const int i = static_cast<int>(std::round(g.x())) + di, j = static_cast<int>(std::round(g.y())) + dj;
        if (i < 0 || j < 0 || i >= w.canopy.nx() || j >= w.canopy.ny()) continue;
        const double d = (w.canopy.node(i, j) - t.position).norm();
        const double cover = std::max(0.0, 1.0 - d / (R + 1.0));
        w.canopy.at(i, j) = std::min(1.0f, w.canopy.at(i, j) + static_cast<float>(0.6 * cover));
      }
  }

  // Undergrowth along trail edges (not along roads near the garage, which are plowed).
  for (const Path* path : net.all()) {
    const int n = static_cast<int>(path->length() * c.undergrowth_per_m);
    for (int k = 0; k < n; ++k) {
      const double arc = rng.uniform(0, path->length());
      const double side = rng.uniform() < 0.5 ? -1.0 : 1.0;
      const double off = path->width_at(arc) / 2 + rng.uniform(0.3, 3.0);
      const double size = rng.uniform(0.3, 1.2), height = rng.uniform(0.3, 1.5);
      const Eigen::Vector2d p0 = path->at(arc);
      if ((p0 - garage).norm() < 60) continue;
      const double h = path->heading_at(arc);
      const Eigen::Vector2d p = p0 + side * off * Eigen::Vector2d(-std::sin(h), std::cos(h));
      if (net.corridor(p).edge_distance < 0.2) continue;
      const double z = w.bare.sample(p);
      for (int q = 0; q < 6; ++q) {
        const Eigen::Vector3d cpos(p.x() + rng.uniform(-size, size), p.y() + rng.uniform(-size, size),
                                   z + rng.uniform(0.2, 1.0) * height);
        clump(w.undergrowth, rng, cpos.cast<float>(), rng.uniform(0.2, 0.45));
      }
    }
  }

  w.shrub_triangles = w.undergrowth.size();

  // Swamp brush: rows of thin stems square to path B, every 3–6 m, out to 14 m each side of the trail.
  for (double arc = net.swamp_begin; arc < net.swamp_end; arc += rng.uniform(3, 6)) {
    const Eigen::Vector2d p0 = net.b.at(arc);
    const double h = net.b.heading_at(arc);
    const Eigen::Vector2d nrm(-std::sin(h), std::cos(h));
    for (double side : {-1.0, 1.0})
      for (double off = net.b.width_at(arc) / 2 + 0.8; off < 14; off += rng.uniform(0.25, 0.6)) {
        const Eigen::Vector2d p = p0 + side * off * nrm + rng.uniform(-0.2, 0.2) * Eigen::Vector2d(std::cos(h), std::sin(h));
        add_cylinder(w.undergrowth, Eigen::Vector3d(p.x(), p.y(), w.bare.sample(p) - 0.1), 0.03,
                     rng.uniform(0.8, 2.2), 3);
      }
  }
}

}  // namespace wiln::sim

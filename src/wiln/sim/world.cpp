#include "wiln/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "wiln/core/error.hpp"

namespace wiln::sim {
namespace {

struct Fnv {
  std::uint64_t h = 0xcbf29ce484222325ull;
  void bytes(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x100000001b3ull;
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    const std::uint64_t n = v.size();
    bytes(&n, sizeof n);
    if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
  }
  void mesh(const TriangleMesh& m) {
    vec(m.vertices);
    vec(m.triangles);
  }
  void grid(const Grid& g) { vec(g.values()); }
};

void build_water(World& w) {
  const River& r = w.paths.river;
  w.water = {};
  w.river_water_z.clear();
  for (const auto& p : r.points) w.river_water_z.push_back(w.bare.sample(p) + 0.5);
  for (size_t k = 0; k + 1 < r.points.size(); ++k) {
    const Eigen::Vector2d a = r.points[k], b = r.points[k + 1];
    if (!w.bare.inside(a) || !w.bare.inside(b)) continue;
    const Eigen::Vector2d d = (b - a).normalized(), n(-d.y(), d.x());
    const double hw = r.width / 2 + 0.5;
    const auto za = static_cast<float>(w.river_water_z[k]), zb = static_cast<float>(w.river_water_z[k + 1]);
    auto v = [](const Eigen::Vector2d& q, float z) { return Eigen::Vector3f(static_cast<float>(q.x()), static_cast<float>(q.y()), z); };
    w.water.add_triangle(v(a - hw * n, za), v(b - hw * n, zb), v(b + hw * n, zb));
    w.water.add_triangle(v(a - hw * n, za), v(b + hw * n, zb), v(a + hw * n, za));
  }
}

}  // namespace

World generate_world(const WorldConfig& config, std::uint64_t seed) {
  if (config.tree_height_max < config.tree_height_min) throw Error("sim: tree_height_max < tree_height_min");
  World w;
  w.config = config;
  w.seed = seed;
  w.paths = generate_paths(seed);
  w.bare = generate_terrain(config, seed, w.paths);
  build_water(w);
  generate_forest(w);
  generate_snow(w);
  w.finalize();  // surface = bare + snow, needed to seat the buildings
  generate_structures(w);
  w.finalize();
  return w;
}

World flat_world(double half_extent, double resolution) {
  World w;
  w.config.resolution = resolution;
  const int n = static_cast<int>(std::ceil(2 * half_extent / resolution)) + 1;
  w.bare = Grid(Eigen::Vector2d(-half_extent, -half_extent), resolution, n, n, 0.0f);
  w.snow = Grid(w.bare.origin(), resolution, n, n, 0.0f);
  w.canopy = Grid(w.bare.origin(), resolution, n, n, 0.0f);
  w.finalize();
  return w;
}

void World::finalize() {
  surface = Grid(bare.origin(), bare.resolution(), bare.nx(), bare.ny());
  for (int j = 0; j < bare.ny(); ++j)
    for (int i = 0; i < bare.nx(); ++i) surface.at(i, j) = bare.at(i, j) + snow.at(i, j);
  tree_origin = bare.origin();
  tree_nx = static_cast<int>((bare.max_corner().x() - tree_origin.x()) / tree_cell) + 1;
  tree_ny = static_cast<int>((bare.max_corner().y() - tree_origin.y()) / tree_cell) + 1;
  tree_buckets.assign(static_cast<size_t>(tree_nx) * tree_ny, {});
  for (std::uint32_t k = 0; k < trees.size(); ++k) {
    const Eigen::Vector2d g = (trees[k].position - tree_origin) / tree_cell;
    const int i = std::clamp(static_cast<int>(g.x()), 0, tree_nx - 1), j = std::clamp(static_cast<int>(g.y()), 0, tree_ny - 1);
    tree_buckets[static_cast<size_t>(j) * tree_nx + i].push_back(k);
  }
}

double World::ground_height(const Eigen::Vector2d& p) const {
  double z = surface.sample(p);
  for (const Deck& d : decks)
    if (d.area.contains(p)) z = std::max(z, d.z);
  return z;
}

namespace {
// Does a circle intersect an oriented rectangle?
bool circle_hits(const Rect2& r, const Eigen::Vector2d& c, double radius) {
  const Eigen::Vector2d d = c - r.centre;
  const double cs = std::cos(r.yaw), sn = std::sin(r.yaw);
  const double lx = cs * d.x() + sn * d.y(), ly = -sn * d.x() + cs * d.y();
  const double qx = std::clamp(lx, -r.half_length, r.half_length), qy = std::clamp(ly, -r.half_width, r.half_width);
  return (lx - qx) * (lx - qx) + (ly - qy) * (ly - qy) <= radius * radius;
}
// Separating-axis test for two oriented rectangles.
bool rects_hit(const Rect2& a, const Rect2& b) {
  const auto ca = a.corners(), cb = b.corners();
  for (const Rect2* r : {&a, &b})
    for (double ang : {r->yaw, r->yaw + M_PI / 2}) {
      const Eigen::Vector2d axis(std::cos(ang), std::sin(ang));
      double amin = 1e18, amax = -1e18, bmin = 1e18, bmax = -1e18;
      for (const auto& p : ca) amin = std::min(amin, p.dot(axis)), amax = std::max(amax, p.dot(axis));
      for (const auto& p : cb) bmin = std::min(bmin, p.dot(axis)), bmax = std::max(bmax, p.dot(axis));
      if (amax < bmin || bmax < amin) return false;
    }
  return true;
}
}  // namespace

std::optional<std::string> World::collision(const Rect2& fp) const {
  const double reach = std::hypot(fp.half_length, fp.half_width) + 1.0;
  if (!tree_buckets.empty()) {
    const Eigen::Vector2d g = (fp.centre - tree_origin) / tree_cell;
    const int r = static_cast<int>(std::ceil(reach / tree_cell));
    for (int dj = -r; dj <= r; ++dj)
      for (int di = -r; di <= r; ++di) {
        const int i = static_cast<int>(g.x()) + di, j = static_cast<int>(g.y()) + dj;
        if (i < 0 || j < 0 || i >= tree_nx || j >= tree_ny) continue;
        for (std::uint32_t k : tree_buckets[static_cast<size_t>(j) * tree_nx + i])
          if (circle_hits(fp, trees[k].position, trees[k].trunk_radius)) return "tree " + std::to_string(k);
      }
  }
  for (const Building& b : buildings)
    if (rects_hit(fp, b.footprint())) return "building " + b.name;
  bool on_deck = false;
  for (const Deck& d : decks) {
    if (!d.area.contains(fp.centre)) continue;
    on_deck = true;
    const double cs = std::cos(d.area.yaw), sn = std::sin(d.area.yaw);
    for (const auto& c : fp.corners()) {
      const Eigen::Vector2d q = c - d.area.centre;
      const double lx = cs * q.x() + sn * q.y(), ly = -sn * q.x() + cs * q.y();
      if (std::abs(lx) < d.area.half_length && std::abs(ly) > d.area.half_width) return std::string("bridge railing");
    }
  }
  if (!on_deck) {
    const River& r = paths.river;
    for (size_t k = 0; k + 1 < r.points.size(); ++k) {
      if ((r.points[k] - fp.centre).squaredNorm() > 900) continue;
      const Eigen::Vector2d a = r.points[k], d = r.points[k + 1] - a;
      const double t = std::clamp((fp.centre - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
      if ((a + t * d - fp.centre).norm() < r.width / 2) return std::string("river");
    }
  }
  return std::nullopt;
}

std::uint64_t World::hash() const {
  Fnv f;
  f.bytes(&seed, sizeof seed);
  f.grid(bare);
  f.grid(snow);
  f.grid(canopy);
  f.mesh(trunks);
  f.mesh(crowns);
  f.mesh(undergrowth);
  f.mesh(railings);
  f.mesh(water);
  if (!crown_snow.triangles.empty()) f.mesh(crown_snow);  // only after accumulation: teach-time hashes unchanged
  for (const Path* p : paths.all()) f.vec(p->points);
  for (const Building& b : buildings) {
    const double v[8] = {b.base.x(), b.base.y(), b.base.z(), b.length, b.width, b.height, b.yaw, b.roof_snow};
    f.bytes(v, sizeof v);
  }
  return f.h;
}

std::vector<std::pair<Material, TriangleMesh>> World::meshes() const {
  std::vector<std::pair<Material, TriangleMesh>> out;
  out.emplace_back(Material::Snow, surface.mesh());
  out.emplace_back(Material::Bark, trunks);
  out.emplace_back(Material::Foliage, crowns);
  out.emplace_back(Material::Foliage, undergrowth);
  out.emplace_back(Material::Wall, railings);
  out.emplace_back(Material::Water, water);
  out.emplace_back(Material::Snow, crown_snow);
  TriangleMesh walls, roofs, vehicles;
  for (const Building& b : buildings) building_meshes(b, b.material == Material::Vehicle ? vehicles : walls, roofs);
  out.emplace_back(Material::Wall, std::move(walls));
  out.emplace_back(Material::Roof, std::move(roofs));
  out.emplace_back(Material::Vehicle, std::move(vehicles));
  return out;
}

}  // namespace wiln::sim

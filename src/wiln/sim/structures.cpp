// Man-made structures of §4.3 / Fig. 8 and §5.3: the garage area (buildings, a parked-vehicle slot,
// concrete blocks), the cabin, the gazebo, and the bridge over the river.
#include <algorithm>
#include <cmath>

#include "wiln/sim/rng.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {
namespace {

double min_corner_height(const Grid& g, const Rect2& r) {
  double z = g.sample(r.centre);
  for (const auto& c : r.corners()) z = std::min(z, g.sample(c));
  return z;
}

}  // namespace

void building_meshes(const Building& b, TriangleMesh& walls, TriangleMesh& roofs) {
  if (b.open) {
    // Gazebo: four posts and a roof, open sides (the lidar sees through it).
    const double c = std::cos(b.yaw), s = std::sin(b.yaw);
    for (int k = 0; k < 4; ++k) {
      const double x = (k & 1 ? 0.5 : -0.5) * (b.length - 0.3), y = (k & 2 ? 0.5 : -0.5) * (b.width - 0.3);
      add_box(walls, b.base + Eigen::Vector3d(c * x - s * y, s * x + c * y, 0), 0.15, 0.15, b.height, b.yaw);
    }
  } else {
    add_box(walls, b.base, b.length, b.width, b.height, b.yaw);
  }
  if (b.roof_rise > 0)
    add_gable_roof(roofs, b.base + Eigen::Vector3d(0, 0, b.height + b.roof_snow), b.length, b.width, b.roof_rise,
                   b.yaw, 0.4);
  else if (b.roof_snow > 0)
    add_box(roofs, b.base + Eigen::Vector3d(0, 0, b.height), b.length, b.width, b.roof_snow, b.yaw);
}

void generate_structures(World& w) {
  Rng rng(w.seed, stream::kStructures);
  const Eigen::Vector2d garage = w.paths.place("garage").position;
  auto place = [&](std::string name, Eigen::Vector2d at, double L, double W, double H, double rise, double yaw,
                   bool open = false, Material m = Material::Wall) {
    Building b;
    b.name = std::move(name);
    b.length = L;
    b.width = W;
    b.height = H;
    b.roof_rise = rise;
    b.yaw = yaw;
    b.open = open;
    b.material = m;
    b.base = Eigen::Vector3d(at.x(), at.y(), 0);
    b.base.z() = min_corner_height(w.surface, b.footprint()) - 0.3;  // foundations sit in the ground
    w.buildings.push_back(b);
  };
  auto j = [&](double a) { return rng.uniform(-a, a); };

  // Garage area: buildings north of the plowed yard (paths A and C leave it east and south-west).
  place("garage", garage + Eigen::Vector2d(-5 + j(2), 34 + j(2)), 24, 14, 6, 2.5, 0.05 + j(0.05));
  place("workshop", garage + Eigen::Vector2d(26 + j(2), 32 + j(2)), 12, 9, 4, 1.8, -0.1 + j(0.05));
  place("residence", garage + Eigen::Vector2d(-38 + j(2), 10 + j(2)), 16, 10, 5, 2.2, 1.5 + j(0.05));
  // Concrete blocks along the yard's south edge (moved between runs: §6.5).
  for (int k = 0; k < 4; ++k)
    place("block " + std::to_string(k), garage + Eigen::Vector2d(8 + 2.4 * k + j(0.3), -16 + j(0.3)), 1.8, 0.6, 0.8,
          0, 0.0);

  // Cabin at the end of A and B, beside its clearing; gazebo at the end of C.
  const Eigen::Vector2d cabin = w.paths.place("cabin").position;
  place("cabin", cabin + Eigen::Vector2d(12 + j(1), 9 + j(1)), 9, 7, 3.5, 2.0, 0.6 + j(0.1));
  const Eigen::Vector2d gazebo = w.paths.place("gazebo").position;
  const double gh = w.paths.c.heading_at(w.paths.c.length());
  place("gazebo", gazebo + 7.0 * Eigen::Vector2d(std::cos(gh), std::sin(gh)), 5, 5, 2.6, 1.5, gh, true);

  // Bridge: a deck spanning the river on path A, with railings, level with the trail at both ends.
  const Eigen::Vector2d bridge = w.paths.place("bridge").position;
  const auto nb = w.paths.a.nearest(bridge);
  const double bh = w.paths.a.heading_at(nb.arc);
  const double span = w.paths.river.width + 10.0, deck_w = 4.6;
  const Eigen::Vector2d dir(std::cos(bh), std::sin(bh)), nrm(-dir.y(), dir.x());
  const double z = std::max(w.surface.sample(bridge - 0.5 * span * dir), w.surface.sample(bridge + 0.5 * span * dir));
  w.decks.push_back({Rect2{bridge, span / 2, deck_w / 2, bh}, z});
  Building deck;
  deck.name = "bridge";
  deck.length = span;
  deck.width = deck_w;
  deck.height = 0.4;
  deck.yaw = bh;
  deck.base = Eigen::Vector3d(bridge.x(), bridge.y(), z - 0.4);
  // The deck is geometry but not an obstacle; railings are (collision checks them as thin boxes).
  TriangleMesh walls, roofs;
  building_meshes(deck, walls, roofs);
  w.railings.append(walls);
  for (double side : {-1.0, 1.0}) {
    const Eigen::Vector2d c = bridge + side * (deck_w / 2 + 0.05) * nrm;
    add_box(w.railings, Eigen::Vector3d(c.x(), c.y(), z), span, 0.1, 1.0, bh);
  }
}

}  // namespace wiln::sim

#pragma once
// The simulated world: terrain, snow, path network, forest, buildings. Generated once from a seed
// (generate_world: same seed and config → the same world, bit for bit, checked by World::hash()), then
// ray-cast by the lidar through a Scene (scene.hpp) and queried by the vehicle (height, collisions).
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "wiln/sim/grid.hpp"
#include "wiln/sim/mesh.hpp"
#include "wiln/sim/paths.hpp"
#include "wiln/sim/sim_config.hpp"

namespace wiln::sim {

struct Tree {
  Eigen::Vector2d position;
  float base_z = 0, height = 0, trunk_radius = 0, crown_base = 0, crown_radius = 0;
  // This tree's needle clumps in World::crowns: triangles [crown_first, crown_first + crown_count). Snow load
  // (apply_accumulation) bends each tree's branches about its own trunk, so it must find them.
  std::uint32_t crown_first = 0, crown_count = 0;
};

// A box building (walls) with an optional gable roof; open = posts only (the gazebo).
struct Building {
  std::string name;
  Eigen::Vector3d base = Eigen::Vector3d::Zero();  // centre of the footprint, z = floor
  double length = 0, width = 0, height = 0, roof_rise = 0, yaw = 0;
  bool open = false;
  Material material = Material::Wall;
  double roof_snow = 0;  // snow on the roof, m (accumulation raises it, §6.2)
  Rect2 footprint() const { return {base.head<2>(), length / 2, width / 2, yaw}; }
};

// A drivable deck above the terrain (the bridge).
struct Deck {
  Rect2 area;
  double z = 0;
};

struct World {
  WorldConfig config;
  std::uint64_t seed = 0;
  double days_after = 0;          // accumulation applied (0 = teach-time world)

  Grid bare;                      // bare-earth terrain height
  Grid snow;                      // snow depth on the ground
  Grid canopy;                    // crown cover fraction in [0, 1]
  Grid surface;                   // bare + snow: what the lidar sees and the vehicle rides on
  PathNetwork paths;
  std::vector<Tree> trees;
  std::vector<Building> buildings;
  std::vector<Deck> decks;
  TriangleMesh trunks, crowns, undergrowth, railings, water;
  std::size_t shrub_triangles = 0;  // undergrowth's first triangles are shrub clumps (the rest: swamp stems)
  TriangleMesh crown_snow;          // snow lumps lying on loaded branches (empty at teach time, §5.3)
  std::vector<double> river_water_z;  // water level at each river centreline point

  // Surface the vehicle stands on at p (the snow surface, or a deck above it).
  double ground_height(const Eigen::Vector2d& p) const;
  // What a footprint rectangle hits ("tree 123", "building garage", "river"), if anything.
  std::optional<std::string> collision(const Rect2& footprint) const;
  // Recomputes surface from bare + snow and rebuilds the collision index (after editing any layer).
  void finalize();
  // FNV-1a over every grid and mesh: equal hashes ⇔ identical worlds (the determinism contract).
  std::uint64_t hash() const;
  // Meshes the lidar sees, with their material (the ground mesh is built from `surface`).
  std::vector<std::pair<Material, TriangleMesh>> meshes() const;

  // Tree index for collisions: bucket grid of tree indices.
  double tree_cell = 10.0;
  Eigen::Vector2d tree_origin = Eigen::Vector2d::Zero();
  int tree_nx = 0, tree_ny = 0;
  std::vector<std::vector<std::uint32_t>> tree_buckets;
};

// The full procedural world (terrain, paths, forest, buildings, snow). Deterministic in (config, seed).
World generate_world(const WorldConfig& config, std::uint64_t seed);

// A bare test world: flat snow-free ground at z = 0 over [-half, half]², no paths, no trees.
World flat_world(double half_extent, double resolution = 2.0);

// Layers (one file each).
Grid generate_terrain(const WorldConfig& c, std::uint64_t seed, const PathNetwork& net);
void generate_forest(World& w);      // trees, crowns, undergrowth, swamp brush, canopy grid
void generate_structures(World& w);  // garage area, cabin, gazebo, bridge, blocks
void generate_snow(World& w);        // settled snow depth (teach time)

// Geometry of one building (walls + roof), regenerated when roof snow changes.
void building_meshes(const Building& b, TriangleMesh& walls, TriangleMesh& roofs);

}  // namespace wiln::sim

namespace wiln::sim {
// Distance from every node of `g`'s lattice to the river centreline, exact up to `reach` (else `reach`).
Grid river_distance(const Grid& g, const River& r, double reach);

// Plowed ground: the garage yard and the roads leaving it (§5.3: intermittent plowing in the garage area).
bool plowed(const World& w, const Eigen::Vector2d& p);
}  // namespace wiln::sim

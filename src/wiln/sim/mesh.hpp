#pragma once
// Triangle meshes and the primitive shapes the world is built from. Every world object becomes triangles
// once, at generation time; the lidar then only ray-casts (Embree), nothing is rebuilt per sweep.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace wiln::sim {

// What a surface is made of: sets the lidar intensity (905 nm reflectivity) and, for water, whether it
// returns at all.
enum class Material : std::uint8_t {
  Snow = 0,     // ground covered in snow (the whole winter terrain)
  Bark,         // trunks
  Foliage,      // conifer crowns and undergrowth: the "blobs of randomly distributed points" of §6.1
  Wall,         // building walls, bridge, gazebo, blocks
  Roof,         // roofs (accumulate snow, §6.2)
  Water,        // open river water: no return (specular at grazing incidence)
  Vehicle,      // parked truck (§5.3, R14)
  Count
};
const char* material_name(Material m);
// Diffuse reflectivity at 905 nm in [0, 1].
float reflectivity(Material m);

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;

  void add_triangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c);
  void append(const TriangleMesh& other);
  std::size_t size() const { return triangles.size(); }
};

// An axis box rotated by `yaw` about z, base centre at `base` (z = bottom).
void add_box(TriangleMesh& m, const Eigen::Vector3d& base, double length, double width, double height, double yaw);
// A gable roof over such a box: ridge along the length, `rise` above the eaves at z = base.z.
void add_gable_roof(TriangleMesh& m, const Eigen::Vector3d& base, double length, double width, double rise,
                    double yaw, double overhang);
// A vertical cylinder (prism with `sides` faces, no caps) from `base` up `height`.
void add_cylinder(TriangleMesh& m, const Eigen::Vector3d& base, double radius, double height, int sides);

// A world-plane 2-D oriented rectangle: for collision tests and top views.
struct Rect2 {
  Eigen::Vector2d centre;
  double half_length = 0, half_width = 0, yaw = 0;
  bool contains(const Eigen::Vector2d& p, double inflate = 0) const;
  std::array<Eigen::Vector2d, 4> corners() const;
};

}  // namespace wiln::sim

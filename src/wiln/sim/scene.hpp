#pragma once
// The world's ray-casting scene: every mesh in one Intel Embree 3 BVH, built once. The lidar casts its
// rays in packets of 16 (rtcIntersect16, coherent: one packet = 16 lasers of one firing).
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "wiln/sim/mesh.hpp"

namespace wiln::sim {

struct World;

class Scene {
 public:
  explicit Scene(const World& world);
  explicit Scene(const std::vector<std::pair<Material, TriangleMesh>>& meshes);
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // Up to 16 rays (structure of arrays). Unit directions. range[i] = +inf when nothing within tfar.
  struct Packet {
    alignas(64) float ox[16], oy[16], oz[16], dx[16], dy[16], dz[16];
    alignas(64) float range[16], cos_incidence[16];
    Material material[16];
    int count = 0;
  };
  void cast(Packet& p, float tnear, float tfar) const;
  // One ray (tests, collision probes). Returns +inf when nothing is hit.
  float cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float tfar, Material* material = nullptr) const;

  std::size_t triangle_count() const { return triangles_; }

 private:
  void build(const std::vector<std::pair<Material, TriangleMesh>>& meshes);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t triangles_ = 0;
};

}  // namespace wiln::sim

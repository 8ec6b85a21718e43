#pragma once
// Objects moving during a run: people walking and cars driving along the paths, so that a dynamic-point
// filter (§3.3's map maintenance; the report's R14 truck is the static version) can be judged in closed
// loop. Off by default (movers.count = 0). Each mover walks back and forth over a window of a path at
// constant speed: its pose is a pure function of time, drawn once from the world seed (stream kMovers), so
// two simulators on one world see the same movers at the same times. They are boxes, ray-cast analytically
// by the lidar (not in the Embree scene, which is built once); the vehicle does not collide with them.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "wiln/sim/mesh.hpp"
#include "wiln/sim/paths.hpp"
#include "wiln/sim/sim_config.hpp"

namespace wiln::sim {

struct World;

struct Mover {
  std::string kind;              // "person" or "car"
  double length = 0.5, width = 0.5, height = 1.8;
  Path path;                     // the path it moves along (a copy: movers outlive nothing)
  double arc0 = 0, arc1 = 0;     // window of the path it goes back and forth over
  double speed = 1.3;            // m/s
  double phase = 0;              // distance already travelled at t = 0, m
  double offset = 0;             // lateral offset from the centreline (left > 0), m
};

// A mover's box at one instant, world frame: bottom centre, heading, half extents.
struct MoverBox {
  Eigen::Vector3d base = Eigen::Vector3d::Zero();
  double yaw = 0, half_length = 0, half_width = 0, height = 0;
  Material material = Material::Vehicle;
  const char* kind = "car";  // "car" or "person"
};

class Movers {
 public:
  Movers() = default;
  // `count` movers drawn from the world's seed: cars on path C's road, people on any path.
  Movers(const World& world, const MoversConfig& config);
  // Given movers (tests, scripted scenes).
  Movers(const World& world, std::vector<Mover> movers);

  bool empty() const { return movers_.empty(); }
  const std::vector<Mover>& movers() const { return movers_; }
  // Every mover's box at time t (standing on the ground).
  std::vector<MoverBox> boxes(double t) const;
  MoverBox box(std::size_t k, double t) const;

 private:
  const World* world_ = nullptr;
  std::vector<Mover> movers_;
};

// Nearest hit of the ray o + r·d (unit d) with any box, within (tnear, tfar); +inf when none.
float cast_boxes(const std::vector<MoverBox>& boxes, const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tnear,
                 float tfar, float* cos_incidence = nullptr, Material* material = nullptr);

}  // namespace wiln::sim

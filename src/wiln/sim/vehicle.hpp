#pragma once
// A skid-steer UGV like the report's Warthog (§4.1: 2.13 × 1.52 m, 590 kg, tracks). Body-velocity
// commands (v, ω) become left/right track-speed targets (the platform's kinematic linear mapping, §4.1),
// reached through a first-order response with an acceleration limit. Skid-steering slips: the body turns
// slower than the tracks' kinematic ω — more at high |ω| and on loose snow (ICR expansion, Baril et al.
// 2020, as §5.4 cites) — so a kinematic model is wrong in tight turns exactly as the report observed. The
// body follows the terrain (z, roll, pitch through a suspension low-pass) and collisions with trunks,
// buildings, railings or the river stop it and are reported (an "intervention").
#include <cstdint>
#include <optional>
#include <string>

#include "wiln/core/transform.hpp"
#include "wiln/sim/rng.hpp"
#include "wiln/sim/sim_config.hpp"

namespace wiln::sim {

struct World;
struct Rect2;

struct Command {
  double v = 0;      // m/s, forward
  double omega = 0;  // rad/s, counter-clockwise
};

struct VehicleState {
  double x = 0, y = 0, yaw = 0;     // planar pose of base_link (ground contact, footprint centre)
  double z = 0, roll = 0, pitch = 0;  // from the terrain, low-passed by the suspension
  double track_left = 0, track_right = 0;  // track surface speeds, m/s (what the encoders measure)
  double v = 0, v_lateral = 0, omega = 0;   // actual body velocities
  bool immobilized = false;
  Isometry3 pose() const { return from_xyz_rpy(x, y, z, roll, pitch, yaw); }
};

class Vehicle {
 public:
  Vehicle(const VehicleConfig& c, std::uint64_t seed);
  // Places the vehicle at (x, y, yaw) on the terrain, at rest.
  void reset(const World& w, double x, double y, double yaw);
  // Advances by dt under `cmd`. Returns what it collided with, if anything (the vehicle then stops in place).
  std::optional<std::string> step(const World& w, const Command& cmd, double dt);
  const VehicleState& state() const { return s_; }
  VehicleState& state() { return s_; }
  // The footprint rectangle at the current pose.
  Rect2 footprint() const;
  // The body box in base_link coordinates (min xyz, max xyz): occludes the lidar.
  Eigen::Matrix<double, 6, 1> body_box() const;
  // Slip model (exposed for tests): body ω for a kinematic track ω on ground with `snow` ∈ [0, 1].
  double body_omega(double omega_kin, double snow) const;
  const VehicleConfig& config() const { return c_; }

 private:
  void follow_terrain(const World& w, double dt);
  VehicleConfig c_;
  Rng rng_;
  VehicleState s_;
  double slip_state_ = 0;  // slowly varying slip perturbation
};

}  // namespace wiln::sim

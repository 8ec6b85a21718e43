#pragma once
// The closed-loop API (issue 5): `Simulator sim(world, config, seed); sim.reset(x, y, yaw);` then
// `auto out = sim.step(dt, command);` advances the world by dt (in physics steps of config.physics_dt) and
// returns every sensor message produced meanwhile — lidar sweeps, IMU samples, wheel-encoder samples, GNSS
// fixes — on one simulated clock, with the ground-truth pose. Lock-step by default (as fast as the CPU
// allows); config.real_time paces step() to the wall clock.
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "wiln/core/point_cloud.hpp"
#include "wiln/sim/lidar.hpp"
#include "wiln/sim/movers.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/sim/sensors.hpp"
#include "wiln/sim/sim_config.hpp"
#include "wiln/sim/trajectory.hpp"
#include "wiln/sim/vehicle.hpp"
#include "wiln/sim/weather.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {

struct GroundTruth {
  double t = 0;
  Isometry3 pose = Isometry3::Identity();  // world ← base_link
  double v = 0, v_lateral = 0, omega = 0;   // body velocities
  double track_left = 0, track_right = 0;
};

struct Event {
  double t = 0;
  std::string kind;    // "collision", "immobilized", "off_trail"
  std::string detail;  // what was hit, distance off the trail...
};

struct StepOutput {
  std::vector<PointCloud> sweeps;  // stamp = sweep start; points in the lidar frame at their firing time
  std::vector<Isometry3> sweep_poses;  // world ← lidar at each sweep's stamp (ground truth)
  std::vector<ImuSample> imu;
  std::vector<WheelSample> wheels;
  std::vector<GnssFix> gnss;
  std::vector<GroundTruth> truth;  // one per physics step
  std::vector<Event> events;
  // Ground truth of the movers (config.movers) at each sweep's stamp; empty when there are none.
  std::vector<std::vector<MoverBox>> sweep_movers;
};

class Simulator {
 public:
  // The world must outlive the simulator. Builds the ray-casting scene (or shares `scene`, built from the
  // same world, to save time when several simulators run on one world).
  Simulator(const World& world, const SimConfig& config, std::uint64_t seed,
            std::shared_ptr<const Scene> scene = nullptr);

  void reset(double x, double y, double yaw);
  // Moves the vehicle (at rest) to a new pose without resetting the clock: an operator repositioning the robot
  // during an intervention. The IMU's difference history is set to rest at the new pose, so the jump is not felt
  // as an acceleration and the IMU keeps its rate and phase.
  void teleport(double x, double y, double yaw);
  StepOutput step(double dt, const Command& cmd);

  double time() const { return t_; }
  const VehicleState& vehicle() const { return vehicle_.state(); }
  Isometry3 pose() const { return vehicle_.state().pose(); }
  const Lidar& lidar() const { return lidar_; }
  Isometry3 imu_extrinsic() const { return T_base_imu_; }
  const World& world() const { return world_; }
  const SimConfig& config() const { return config_; }
  const std::shared_ptr<const Scene>& scene() const { return scene_; }
  int collisions() const { return collisions_; }
  // People and cars moving during the run (config.movers; empty by default). Their boxes at time t are the
  // ground truth a dynamic-point filter is judged against.
  const Movers& movers() const { return movers_; }
  // Canopy hiding the sky around p (GNSS occlusion): mean crown cover within 16 m.
  double sky_occlusion(const Eigen::Vector2d& p) const;

 private:
  void physics_step(StepOutput& out);
  const World& world_;
  SimConfig config_;
  std::shared_ptr<const Scene> scene_;
  Vehicle vehicle_;
  Lidar lidar_;
  Imu imu_;
  WheelEncoders wheels_;
  Gnss gnss_;
  Precipitation precip_;
  Movers movers_;
  Isometry3 T_base_imu_;
  PoseBuffer poses_{1.0};
  Isometry3 imu_prev_[2];  // IMU poses at the two previous physics steps (central differences)
  int imu_history_ = 0;
  double t_ = 0, next_sweep_ = 0, imu_accum_ = 0;
  Command cmd_;
  int collisions_ = 0;
  bool in_collision_ = false, reported_immobilized_ = false;
  std::optional<std::chrono::steady_clock::time_point> wall_start_;
};

}  // namespace wiln::sim

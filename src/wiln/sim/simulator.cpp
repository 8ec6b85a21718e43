#include "wiln/sim/simulator.hpp"

#include <cmath>
#include <thread>

#include "wiln/core/error.hpp"

namespace wiln::sim {
namespace {
Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}
}  // namespace

Simulator::Simulator(const World& world, const SimConfig& config, std::uint64_t seed, std::shared_ptr<const Scene> scene)
    : world_(world),
      config_(config),
      scene_(scene ? std::move(scene) : std::make_shared<const Scene>(world)),
      vehicle_(config.vehicle, seed),
      lidar_(config.lidar, seed, Vehicle(config.vehicle, seed).body_box()),
      imu_(config.imu, seed),
      wheels_(config.wheels, seed),
      gnss_(config.gnss, seed),
      precip_(config.weather),
      movers_(world, config.movers),
      T_base_imu_(parse_xyz_rpy(config.imu.extrinsic)) {
  const double k = 1.0 / (config.imu.rate_hz * config.physics_dt);
  if (std::abs(k - std::round(k)) > 1e-6 || k < 1)
    throw Error("sim: physics_dt must divide the IMU period (1 / imu.rate_hz)");
  if (config.gnss.antenna.size() != 3) throw Error("sim: gnss.antenna must be three values (x y z in base_link, m)");
}

void Simulator::reset(double x, double y, double yaw) {
  vehicle_.reset(world_, x, y, yaw);
  poses_ = PoseBuffer(1.0);
  t_ = 0;
  next_sweep_ = 0;
  imu_history_ = 0;
  imu_accum_ = 0;
  // A new run on a new clock: every sensor samples from t = 0 again and the run's counts start at zero
  // (without this, a second run on one simulator had no wheel samples until the first run's end time).
  wheels_.restart();
  gnss_.restart();
  collisions_ = 0;
  in_collision_ = false;
  reported_immobilized_ = false;
  poses_.push(t_, vehicle_.state().pose());
  wall_start_.reset();
}

void Simulator::teleport(double x, double y, double yaw) {
  vehicle_.reset(world_, x, y, yaw);
  poses_ = PoseBuffer(1.0);
  poses_.push(t_, vehicle_.state().pose());
  // The IMU's difference history becomes "at rest at the new pose": no acceleration from the jump, and no
  // sample skipped, so the IMU keeps its rate and phase (a restarted history shifted it by two physics steps).
  imu_prev_[0] = imu_prev_[1] = vehicle_.state().pose() * T_base_imu_;
  in_collision_ = false;
  reported_immobilized_ = false;
}

double Simulator::sky_occlusion(const Eigen::Vector2d& p) const {
  double sum = world_.canopy.sample(p);
  int n = 1;
  for (double r : {8.0, 16.0})
    for (int k = 0; k < 12; ++k) {
      const double a = k * M_PI / 6;
      sum += world_.canopy.sample(p + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
      ++n;
    }
  return sum / n;
}

void Simulator::physics_step(StepOutput& out) {
  const double dt = config_.physics_dt;
  const auto hit = vehicle_.step(world_, cmd_, dt);
  t_ += dt;
  if (hit) {
    if (!in_collision_) {
      ++collisions_;
      out.events.push_back({t_, "collision", *hit});
    }
    in_collision_ = true;
  } else {
    in_collision_ = false;
  }
  const VehicleState& s = vehicle_.state();
  const Isometry3 pose = s.pose();
  poses_.push(t_, pose);
  out.truth.push_back({t_, pose, s.v, s.v_lateral, s.omega, s.track_left, s.track_right});

  // IMU: central differences of the IMU frame's pose over the last two physics steps give the true
  // angular velocity and acceleration at the previous step, which is when the sample is stamped.
  imu_accum_ += dt;
  const Isometry3 imu_pose = pose * T_base_imu_;
  if (imu_history_ >= 2 && imu_accum_ + 1e-9 >= 1.0 / config_.imu.rate_hz) {
    imu_accum_ = 0;
    const Isometry3& p1 = imu_prev_[1];  // t − dt
    const Isometry3& p0 = imu_prev_[0];  // t − 2 dt
    const Eigen::Vector3d omega = log_so3(p0.linear().transpose() * imu_pose.linear()) / (2 * dt);
    const Eigen::Vector3d acc = (imu_pose.translation() - 2 * p1.translation() + p0.translation()) / (dt * dt);
    const Eigen::Vector3d g(0, 0, -config_.imu.gravity);
    const Eigen::Vector3d f = p1.linear().transpose() * (acc - g);
    // The gyro sees the rotation rate at t − dt in the IMU frame; p0ᵀp2 over 2 dt is it to second order.
    out.imu.push_back(imu_.measure(t_ - dt, omega, f, s.v, 1.0 / config_.imu.rate_hz));
  }
  imu_prev_[0] = imu_prev_[1];
  imu_prev_[1] = imu_pose;
  imu_history_ = std::min(imu_history_ + 1, 2);

  if (auto w = wheels_.step(t_, s.track_left, s.track_right, dt)) out.wheels.push_back(*w);
  if (config_.gnss.enabled) {
    const Eigen::Vector3d antenna = pose * Eigen::Vector3d(config_.gnss.antenna[0], config_.gnss.antenna[1], config_.gnss.antenna[2]);
    if (auto f = gnss_.step(t_, antenna, sky_occlusion({s.x, s.y}), dt)) out.gnss.push_back(*f);
  }

  // A sweep is complete once the clock passes its end: cast it against the buffered trajectory.
  const double period = lidar_.period();
  while (t_ + 1e-9 >= next_sweep_ + period) {
    const double t0 = next_sweep_;
    out.sweeps.push_back(lidar_.sweep(*scene_, t0, [this](double t) { return poses_.at(t); },
                                      precip_.active() ? &precip_ : nullptr, movers_.empty() ? nullptr : &movers_));
    out.sweep_poses.push_back(poses_.at(t0) * lidar_.extrinsic());
    if (!movers_.empty()) out.sweep_movers.push_back(movers_.boxes(t0));
    next_sweep_ += period;
  }
}

StepOutput Simulator::step(double dt, const Command& cmd) {
  if (poses_.empty()) throw Error("sim: call reset() before step()");
  if (!wall_start_) wall_start_ = std::chrono::steady_clock::now() - std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t_));
  cmd_ = cmd;
  StepOutput out;
  const double t_end = t_ + dt;
  while (t_ + 0.5 * config_.physics_dt <= t_end) physics_step(out);
  if (vehicle_.state().immobilized && !reported_immobilized_) {
    out.events.push_back({t_, "immobilized", "deep loose snow off the trail"});
    reported_immobilized_ = true;
  }
  if (config_.real_time)
    std::this_thread::sleep_until(*wall_start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t_)));
  return out;
}

}  // namespace wiln::sim

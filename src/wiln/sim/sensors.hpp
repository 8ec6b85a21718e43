#pragma once
// Proprioceptive sensors on the simulated clock: IMU (XSens MTi-10, 100 Hz), wheel encoders (3 Hall sensors
// per motor, 4 Hz: track speeds), GNSS (Emlid Reach RS+, 5 Hz) whose error grows as canopy hides the sky
// (§5.2, Fig. 12). Noise magnitudes: docs/sim.md (calibrated against borealtc SNOW).
#include <Eigen/Core>
#include <cstdint>
#include <optional>

#include "wiln/sim/rng.hpp"
#include "wiln/sim/sim_config.hpp"

namespace wiln::sim {

struct ImuSample {
  double t = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // rad/s, IMU frame
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // m/s², specific force (reads +g up at rest)
};

struct WheelSample {
  double t = 0;
  double left = 0, right = 0;  // track speeds, m/s, averaged over the sample period
};

struct GnssFix {
  double t = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world frame, m
  double sigma = 0;                                    // reported 1σ horizontal, m
  int satellites = 0;
};

class Imu {
 public:
  Imu(const ImuConfig& c, std::uint64_t seed);
  // True angular velocity (IMU frame), true specific force (IMU frame), ground speed (for vibration).
  ImuSample measure(double t, const Eigen::Vector3d& omega, const Eigen::Vector3d& specific_force, double speed,
                    double dt);
  const Eigen::Vector3d& gyro_bias() const { return bg_; }
  const Eigen::Vector3d& accel_bias() const { return ba_; }

 private:
  ImuConfig c_;
  Rng rng_;
  Eigen::Vector3d bg_, ba_;
};

class WheelEncoders {
 public:
  WheelEncoders(const WheelConfig& c, std::uint64_t seed);
  // Integrates the true track speeds over dt; returns a sample every 1/rate seconds.
  std::optional<WheelSample> step(double t, double left, double right, double dt);
  // A new run on a new clock (Simulator::reset): the next step starts the sampling afresh; the noise stream and
  // the drawn scale errors stay (the same encoders).
  void restart();

 private:
  WheelConfig c_;
  Rng rng_;
  double scale_l_, scale_r_;
  double dist_l_ = 0, dist_r_ = 0;          // true track travel
  std::int64_t counts_l_ = 0, counts_r_ = 0;  // Hall edges at the last sample
  double last_t_ = 0, next_t_ = 0;
  bool started_ = false;
};

class Gnss {
 public:
  Gnss(const GnssConfig& c, std::uint64_t seed);
  // `occlusion` ∈ [0, 1]: canopy hiding the sky around the antenna.
  std::optional<GnssFix> step(double t, const Eigen::Vector3d& truth, double occlusion, double dt);
  void restart() { next_t_ = 0; }  // a new run on a new clock: the next step gives a fix

 private:
  GnssConfig c_;
  Rng rng_;
  Eigen::Vector3d bias_ = Eigen::Vector3d::Zero();  // multipath: Gauss–Markov, τ = 30 s
  double next_t_ = 0;
};

}  // namespace wiln::sim

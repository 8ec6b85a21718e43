#pragma once
// Synthetic sensors for the prior's tests: a robot moving with a constant body twist (v, ω) from a start pose,
// its exact pose at any time (closed form), and what an ideal IMU and ideal wheels on it read.
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "wiln/core/transform.hpp"
#include "wiln/prior/samples.hpp"

namespace wiln::prior::sim {

inline Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

struct Motion {
  Isometry3 T0 = Isometry3::Identity();            // T_world_robot at t0
  Eigen::Vector3d v = Eigen::Vector3d::Zero();     // body linear velocity, robot frame
  Eigen::Vector3d w = Eigen::Vector3d::Zero();     // body angular velocity, robot frame
  Isometry3 robot_to_imu = Isometry3::Identity();  // T_robot_imu
  double t0 = 0;
  double g = 9.80665;

  // R(t) = R0·Exp(ω t); p(t) = p0 + R0 · (∫₀ᵗ Exp(ω s) ds) · v, the integral in closed form (SO(3) left Jacobian).
  Isometry3 pose(double t) const {
    const double tau = t - t0;
    const Eigen::Vector3d phi = w * tau;
    const double th = phi.norm();
    Eigen::Matrix3d J = Eigen::Matrix3d::Identity();
    if (th > 1e-9) {
      const Eigen::Matrix3d K = hat(phi);
      J += (1 - std::cos(th)) / (th * th) * K + (th - std::sin(th)) / (th * th * th) * K * K;
    }
    Isometry3 T = Isometry3::Identity();
    T.linear() = T0.linear() * (th > 0 ? Eigen::AngleAxisd(th, phi / th).toRotationMatrix() : Eigen::Matrix3d::Identity());
    T.translation() = T0.translation() + T0.linear() * (tau * J * v);
    return T;
  }

  ImuSample imu(double t) const {
    const Eigen::Matrix3d R_ri = robot_to_imu.linear();
    const Eigen::Matrix3d R_wi = pose(t).linear() * R_ri;
    const Eigen::Vector3d r = robot_to_imu.translation();
    ImuSample s;
    s.t = t;
    s.gyro = R_ri.transpose() * w;
    // Specific force: gravity reaction plus the IMU point's acceleration (constant twist: ω×v + ω×(ω×r)).
    s.accel = R_wi.transpose() * Eigen::Vector3d(0, 0, g) + R_ri.transpose() * (w.cross(v) + w.cross(w.cross(r)));
    return s;
  }

  WheelSample wheels(double t, double track_width) const {
    return {t, v.x() - 0.5 * w.z() * track_width, v.x() + 0.5 * w.z() * track_width};
  }

  std::vector<ImuSample> imu_stream(double duration, double rate = 100.0) const {
    std::vector<ImuSample> out;
    const int n = static_cast<int>(std::lround(duration * rate));
    for (int k = 0; k <= n; ++k) out.push_back(imu(t0 + k / rate));
    return out;
  }
};

// Angle of R_a^T R_b.
inline double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) { return rotation_angle(a.transpose() * b); }

}  // namespace wiln::prior::sim

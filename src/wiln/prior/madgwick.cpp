#include "wiln/prior/madgwick.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "wiln/core/error.hpp"

namespace wiln::prior {

namespace {
bool finite(const ImuSample& s) { return std::isfinite(s.t) && s.gyro.allFinite() && s.accel.allFinite(); }

std::string fmt(const char* f, double a, double b = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

// q ⊗ Exp(θ): the exact rotation by rotation vector θ expressed in the body frame.
Eigen::Quaterniond exp_body(const Eigen::Quaterniond& q, const Eigen::Vector3d& theta) {
  const double angle = theta.norm();
  Eigen::Quaterniond d;
  if (angle < 1e-12) {
    d = Eigen::Quaterniond(1.0, 0.5 * theta.x(), 0.5 * theta.y(), 0.5 * theta.z());
  } else {
    const double s = std::sin(0.5 * angle) / angle;
    d = Eigen::Quaterniond(std::cos(0.5 * angle), s * theta.x(), s * theta.y(), s * theta.z());
  }
  return (q * d).normalized();
}
}  // namespace

MadgwickFilter::MadgwickFilter(MadgwickOptions options, Warnings* warnings) : opt_(options), warnings_(warnings) {}

Eigen::Quaterniond MadgwickFilter::attitude_from_gravity(const Eigen::Vector3d& a) {
  // At rest the accelerometer measures R^T · (0,0,g): the body-frame "up". roll = atan2(ay, az),
  // pitch = atan2(−ax, √(ay²+az²)) for R = Rz·Ry·Rx (transform.hpp's convention).
  const double roll = std::atan2(a.y(), a.z());
  const double pitch = std::atan2(-a.x(), std::hypot(a.y(), a.z()));
  return Eigen::Quaterniond(Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
}

bool MadgwickFilter::initialize(std::span<const ImuSample> window, bool moving) {
  // Pass 1: is the window stationary (RMS of ‖ω‖ small, ‖a‖ steady)?
  Eigen::Vector3d w_sum = Eigen::Vector3d::Zero();
  double n_sum = 0, n2_sum = 0, w2_sum = 0;
  int n = 0;
  const ImuSample* first = nullptr;
  for (const auto& s : window) {
    if (!finite(s)) continue;
    if (!first) first = &s;
    w_sum += s.gyro;
    const double an = s.accel.norm();
    n_sum += an;
    n2_sum += an * an;
    w2_sum += s.gyro.squaredNorm();
    ++n;
  }
  if (n == 0) throw Error("Madgwick: no finite IMU sample to initialise the attitude from");
  const double mean_n = n_sum / n;
  const double std_n = std::sqrt(std::max(0.0, n2_sum / n - mean_n * mean_n));
  // The spread of the rate about its mean (RMS, so that one noise spike does not turn a standstill into motion),
  // not its magnitude: the magnitude includes the bias, and a gyro biased beyond stationary_gyro would otherwise
  // never be found still and never get its bias estimated. A mean rate beyond max_gyro_bias is a turn, not a bias.
  const Eigen::Vector3d w_mean = w_sum / n;
  const double w_spread = std::sqrt(std::max(0.0, w2_sum / n - w_mean.squaredNorm()));
  const bool stationary = !moving && n >= 2 && w_spread < opt_.stationary_gyro && w_mean.norm() < opt_.max_gyro_bias &&
                          std_n < opt_.stationary_accel;

  // Pass 2: mean specific force in the frame of the first sample. Still: a plain mean (rotating it by the
  // gyro would only integrate the bias). Moving: each sample is rotated back by the gyro-integrated rotation
  // since the first, so that a robot already turning does not average gravity over several attitudes.
  Eigen::Vector3d a_sum = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_first_i = Eigen::Quaterniond::Identity();
  const ImuSample* prev = nullptr;
  for (const auto& s : window) {
    if (!finite(s) || (prev && !(s.t > prev->t))) continue;
    if (prev && !stationary) q_first_i = exp_body(q_first_i, 0.5 * (prev->gyro + s.gyro) * (s.t - prev->t));
    prev = &s;
    a_sum += q_first_i * s.accel;
  }
  const Eigen::Vector3d a_mean = a_sum / n;
  // Gravity within ±50 %: an accelerometer reporting in g (≈ 1) would otherwise pass, and every later sample
  // would be skipped as "not gravity" by the accel_rejection test: a gyro-only attitude that drifts in roll/pitch.
  if (!(std::abs(a_mean.norm() / opt_.gravity - 1.0) <= 0.5))
    throw Error("Madgwick: mean acceleration of the initial window is " + fmt("%.3g", a_mean.norm()) +
                " m/s^2, not gravity (" + fmt("%.5g", opt_.gravity) +
                "): the accelerometer must report m/s^2 (one in g reads about 1), and the robot be at rest or "
                "driving smoothly");
  // The attitude holds at the window's first sample; the caller integrates the rest of the window.
  initialize(attitude_from_gravity(a_mean), first->t, first->gyro);
  if (stationary && opt_.estimate_gyro_bias) bias_ = w_sum / n;
  return stationary;
}

void MadgwickFilter::initialize(const Eigen::Quaterniond& q_world_imu, double t, const Eigen::Vector3d& gyro) {
  q_ = q_world_imu.normalized();
  t_ = t;
  last_gyro_ = gyro;
  initialized_ = true;
  stats_.accepted++;
}

MadgwickFilter::Step MadgwickFilter::update(const ImuSample& s) {
  if (!finite(s)) {
    stats_.rejected_non_finite++;
    if (warnings_) warnings_->warn("imu_non_finite", "IMU sample with a non-finite value rejected" +
                                                         (std::isfinite(s.t) ? fmt(" at t=%.6f s", s.t) : std::string()));
    return Step::Rejected;
  }
  if (!initialized_) {
    initialize(attitude_from_gravity(s.accel.norm() > 0 ? s.accel : Eigen::Vector3d::UnitZ()), s.t, s.gyro);
    return Step::GyroOnly;
  }
  const double dt = s.t - t_;
  if (!(dt > 0)) {
    stats_.rejected_out_of_order++;
    if (warnings_)
      warnings_->warn("imu_out_of_order", fmt("IMU sample at t=%.6f s rejected: not after the previous one (%.6f s)", s.t, t_));
    return Step::Rejected;
  }
  if (dt > opt_.max_dt) {
    stats_.gaps++;
    stats_.longest_gap = std::max(stats_.longest_gap, dt);
    if (warnings_)
      warnings_->warn("imu_gap", fmt("IMU gap of %.3f s ending at t=%.6f s: attitude integrated across it assuming a "
                                     "rate linear between the two samples",
                                     dt, s.t));
  }
  // Gyro term (paper eq. 42 without the gradient): exact integration of the trapezoid rate.
  const Eigen::Vector3d w = 0.5 * (last_gyro_ + s.gyro) - bias_;
  q_ = exp_body(q_, w * dt);
  last_gyro_ = s.gyro;
  t_ = s.t;
  stats_.accepted++;

  const double an = s.accel.norm();
  if (opt_.gain <= 0) return Step::GyroOnly;
  if (an <= 0 || std::abs(an / opt_.gravity - 1.0) > opt_.accel_rejection) {
    stats_.accel_skipped++;
    return Step::GyroOnly;
  }
  // Gradient of f(q) = R(q)^T·ẑ − â (paper eqs. 25–26 with the earth field d = (0,0,1)), q = (q0 q1 q2 q3).
  const Eigen::Vector3d a = s.accel / an;
  const double q0 = q_.w(), q1 = q_.x(), q2 = q_.y(), q3 = q_.z();
  const double f0 = 2 * (q1 * q3 - q0 * q2) - a.x();
  const double f1 = 2 * (q0 * q1 + q2 * q3) - a.y();
  const double f2 = 1 - 2 * (q1 * q1 + q2 * q2) - a.z();
  Eigen::Vector4d g(-2 * q2 * f0 + 2 * q1 * f1,            // ∂/∂q0
                    2 * q3 * f0 + 2 * q0 * f1 - 4 * q1 * f2,  // ∂/∂q1
                    -2 * q0 * f0 + 2 * q3 * f1 - 4 * q2 * f2,  // ∂/∂q2
                    2 * q1 * f0 + 2 * q2 * f1);               // ∂/∂q3
  const double gn = g.norm();
  if (gn < 1e-12) return Step::Corrected;  // already exact: nothing to normalise
  // Paper eq. 44: q̇ = q̇_ω − β ∇f/‖∇f‖. Across a gap the step is capped at max_dt: one step of β·(1 s)
  // would overshoot a small error instead of reducing it.
  g *= opt_.gain * std::min(dt, opt_.max_dt) / gn;
  q_ = Eigen::Quaterniond(q_.w() - g(0), q_.x() - g(1), q_.y() - g(2), q_.z() - g(3)).normalized();
  return Step::Corrected;
}

}  // namespace wiln::prior

#include "wiln/sim/sensors.hpp"

#include <algorithm>
#include <cmath>

namespace wiln::sim {
namespace {
Eigen::Vector3d normal3(Rng& r) { return {r.normal(), r.normal(), r.normal()}; }
}  // namespace

Imu::Imu(const ImuConfig& c, std::uint64_t seed) : c_(c), rng_(seed, stream::kImu) {
  bg_ = c.gyro_bias_init * normal3(rng_);
  ba_ = c.accel_bias_init * normal3(rng_);
}

ImuSample Imu::measure(double t, const Eigen::Vector3d& omega, const Eigen::Vector3d& f, double speed, double dt) {
  bg_ += c_.gyro_bias_walk * std::sqrt(dt) * normal3(rng_);
  ba_ += c_.accel_bias_walk * std::sqrt(dt) * normal3(rng_);
  // Vibration from tracks on snow grows with speed up to vibration_speed (borealtc SNOW: σ jumps from
  // ≈ 0.2 to ≈ 2 m/s² once the robot moves).
  const double vib = std::min(1.0, std::abs(speed) / c_.vibration_speed);
  const Eigen::Vector3d nv = normal3(rng_), na = normal3(rng_), ng = normal3(rng_), ngv = normal3(rng_);
  ImuSample s;
  s.t = t;
  // Per axis (borealtc: sideways rocking dominates the accelerometer, yaw rate vibrates least).
  const auto axis = [](const std::vector<double>& v, int k) { return k < static_cast<int>(v.size()) ? v[k] : 0.0; };
  s.gyro = omega + bg_ + c_.gyro_noise * ng;
  s.accel = f + ba_ + c_.accel_noise * na;
  for (int k = 0; k < 3; ++k) {
    s.gyro[k] += vib * axis(c_.vibration_gyro, k) * ngv[k];
    s.accel[k] += vib * axis(c_.vibration_accel, k) * nv[k];
  }
  return s;
}

WheelEncoders::WheelEncoders(const WheelConfig& c, std::uint64_t seed) : c_(c), rng_(seed, stream::kWheels) {
  scale_l_ = 1 + c.scale_error * rng_.normal();
  scale_r_ = 1 + c.scale_error * rng_.normal();
}

void WheelEncoders::restart() {
  started_ = false;
  dist_l_ = dist_r_ = 0;
  counts_l_ = counts_r_ = 0;
}

std::optional<WheelSample> WheelEncoders::step(double t, double left, double right, double dt) {
  if (!started_) {
    started_ = true;
    last_t_ = t - dt;
    next_t_ = last_t_ + 1.0 / c_.rate_hz;
  }
  dist_l_ += left * dt * scale_l_;
  dist_r_ += right * dt * scale_r_;
  if (t + 1e-9 < next_t_) return std::nullopt;
  // Hall sensors count edges: speed = Δcounts / counts_per_metre / Δt (quantised), plus electrical noise.
  const double T = t - last_t_;
  WheelSample s;
  s.t = t;
  if (c_.counts_per_metre > 0) {
    const auto cl = static_cast<std::int64_t>(std::floor(dist_l_ * c_.counts_per_metre));
    const auto cr = static_cast<std::int64_t>(std::floor(dist_r_ * c_.counts_per_metre));
    s.left = static_cast<double>(cl - counts_l_) / c_.counts_per_metre / T;
    s.right = static_cast<double>(cr - counts_r_) / c_.counts_per_metre / T;
    counts_l_ = cl;
    counts_r_ = cr;
  } else {
    s.left = dist_l_ / T;
    s.right = dist_r_ / T;
    dist_l_ = dist_r_ = 0;
  }
  s.left += c_.noise * rng_.normal();
  s.right += c_.noise * rng_.normal();
  last_t_ = t;
  next_t_ += 1.0 / c_.rate_hz;
  return s;
}

Gnss::Gnss(const GnssConfig& c, std::uint64_t seed) : c_(c), rng_(seed, stream::kGnss) {}

std::optional<GnssFix> Gnss::step(double t, const Eigen::Vector3d& truth, double occlusion, double dt) {
  const double occ = std::clamp(occlusion, 0.0, 1.0);
  const double sigma = c_.sigma_open + c_.sigma_canopy * occ;
  // Multipath bias wanders with τ = 30 s; its stationary σ is the canopy-dependent error.
  const double a = std::exp(-dt / 30.0);
  bias_ = a * bias_ + std::sqrt(1 - a * a) * sigma * Eigen::Vector3d(rng_.normal(), rng_.normal(), 1.5 * rng_.normal());
  if (!c_.enabled || t + 1e-9 < next_t_) return std::nullopt;
  next_t_ = (next_t_ == 0 ? t : next_t_) + 1.0 / c_.rate_hz;
  GnssFix f;
  f.t = t;
  f.sigma = sigma;
  f.satellites = static_cast<int>(std::lround(c_.satellites_open - (c_.satellites_open - c_.satellites_canopy) * occ));
  f.position = truth + bias_ + 0.3 * sigma * Eigen::Vector3d(rng_.normal(), rng_.normal(), rng_.normal());
  return f;
}

}  // namespace wiln::sim

#include "wiln/sim/vehicle.hpp"

#include <algorithm>
#include <cmath>

#include "wiln/sim/world.hpp"

namespace wiln::sim {
namespace {
double approach(double cur, double target, double dt, double tau, double max_rate) {
  double dv = tau > 0 ? (target - cur) * std::min(1.0, dt / tau) : target - cur;
  dv = std::clamp(dv, -max_rate * dt, max_rate * dt);
  return cur + dv;
}
constexpr double kSuspensionTau = 0.08;  // s: the tracks' passive articulation smooths the terrain (§4.1)
}  // namespace

Vehicle::Vehicle(const VehicleConfig& c, std::uint64_t seed) : c_(c), rng_(seed, stream::kVehicle) {}

Rect2 Vehicle::footprint() const { return Rect2{{s_.x, s_.y}, c_.length / 2, c_.width / 2, s_.yaw}; }

Eigen::Matrix<double, 6, 1> Vehicle::body_box() const {
  Eigen::Matrix<double, 6, 1> b;
  b << -c_.length / 2, -c_.width / 2, 0.0, c_.length / 2, c_.width / 2, 0.85;  // Warthog body ≈ 0.85 m tall
  return b;
}

double Vehicle::body_omega(double omega_kin, double snow) const {
  const double chi = 1.0 + c_.slip_omega * std::abs(omega_kin) + c_.slip_snow * snow;
  return omega_kin / chi;
}

void Vehicle::reset(const World& w, double x, double y, double yaw) {
  s_ = VehicleState{};
  s_.x = x;
  s_.y = y;
  s_.yaw = yaw;
  follow_terrain(w, 0.0);
}

void Vehicle::follow_terrain(const World& w, double dt) {
  // Contact points at 80 % of the footprint: the tracks' pads.
  const double c = std::cos(s_.yaw), sn = std::sin(s_.yaw);
  const Eigen::Vector2d p(s_.x, s_.y), fwd(c, sn), left(-sn, c);
  const double hl = 0.4 * c_.length, hw = 0.4 * c_.width;
  const double zf = w.ground_height(p + hl * fwd), zb = w.ground_height(p - hl * fwd);
  const double zl = w.ground_height(p + hw * left), zr = w.ground_height(p - hw * left);
  const double z = 0.25 * (zf + zb + zl + zr);
  const double pitch = -std::atan2(zf - zb, 2 * hl);  // nose up = negative pitch about +y (REP 103)
  const double roll = std::atan2(zl - zr, 2 * hw);
  if (dt <= 0) {
    s_.z = z, s_.pitch = pitch, s_.roll = roll;
    return;
  }
  const double a = std::min(1.0, dt / kSuspensionTau);
  s_.z += a * (z - s_.z);
  s_.pitch += a * (pitch - s_.pitch);
  s_.roll += a * (roll - s_.roll);
}

std::optional<std::string> Vehicle::step(const World& w, const Command& cmd, double dt) {
  // Track-speed targets from the body command (kinematic linear mapping, §4.1).
  const double vmax = c_.max_speed;
  const double tl = std::clamp(cmd.v - cmd.omega * c_.track_width / 2, -vmax, vmax);
  const double tr = std::clamp(cmd.v + cmd.omega * c_.track_width / 2, -vmax, vmax);
  s_.track_left = approach(s_.track_left, tl, dt, c_.time_constant, c_.max_accel);
  s_.track_right = approach(s_.track_right, tr, dt, c_.time_constant, c_.max_accel);

  // Ground: loose snow where it is not packed or plowed.
  const Eigen::Vector2d p(s_.x, s_.y);
  const double depth = w.snow.nx() > 1 ? w.snow.sample(p) : 0.0;
  const double snow = std::clamp(depth / 0.2, 0.0, 1.0);
  // Random slip: a first-order Gauss–Markov process with a 0.5 s correlation time whose stationary 1σ is
  // slip_noise whatever dt (the driving noise is scaled by √(2a − a²); unscaled, σ was slip_noise·√(a/(2 − a)),
  // 0.2 % instead of 2 % at dt = 0.01 s, and it changed with the physics step).
  const double a = std::min(1.0, dt / 0.5);
  slip_state_ += -a * slip_state_ + c_.slip_noise * std::sqrt(2 * a - a * a) * rng_.normal();

  const double v_kin = 0.5 * (s_.track_left + s_.track_right);
  const double w_kin = (s_.track_right - s_.track_left) / c_.track_width;
  if (c_.immobilize_depth > 0 && depth > c_.immobilize_depth && w.paths.corridor(p).edge_distance > 0) s_.immobilized = true;
  if (s_.immobilized) {
    s_.v = s_.omega = s_.v_lateral = 0;
  } else {
    s_.omega = body_omega(w_kin, snow) * (1 + slip_state_);
    s_.v = v_kin * (1 - c_.slip_longitudinal * snow) * (1 + 0.5 * slip_state_);
    s_.v_lateral = -c_.lateral_slip * s_.v * s_.omega;  // the rear skids outward in a turn
  }

  const VehicleState before = s_;
  const double yaw_mid = s_.yaw + 0.5 * s_.omega * dt;
  // v is the speed along the surface (what the tracks turn, what the wheel encoders read): on a slope its
  // horizontal part is v·cos(pitch) (and the lateral one v_lat·cos(roll)); z then follows the terrain. Applied
  // as horizontal speed, the body would cover v·√(1 + m²) in 3-D on a grade m — an unmodelled negative slip.
  const double along = s_.v * std::cos(s_.pitch), across = s_.v_lateral * std::cos(s_.roll);
  s_.x += (std::cos(yaw_mid) * along - std::sin(yaw_mid) * across) * dt;
  s_.y += (std::sin(yaw_mid) * along + std::cos(yaw_mid) * across) * dt;
  s_.yaw = std::remainder(s_.yaw + s_.omega * dt, 2 * M_PI);
  if (auto hit = w.collision(footprint())) {
    s_ = before;  // stopped against the obstacle
    s_.v = s_.omega = s_.v_lateral = 0;
    s_.track_left = s_.track_right = 0;
    return hit;
  }
  follow_terrain(w, dt);
  return std::nullopt;
}

}  // namespace wiln::sim

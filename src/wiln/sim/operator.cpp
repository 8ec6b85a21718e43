#include "wiln/sim/operator.hpp"

#include <algorithm>
#include <cmath>

namespace wiln::sim {

Operator::Operator(Path path, const OperatorConfig& c, std::uint64_t seed)
    : path_(std::move(path)), c_(c), rng_(seed, stream::kOperator) {}

Command Operator::command(double x, double y, double yaw, double dt) {
  if (done_ || path_.points.size() < 2) return {};
  elapsed_ += dt;
  if (elapsed_ <= c_.start_delay) return {};  // standing still at the start
  const Eigen::Vector2d p(x, y);
  // Progress only moves forward (a round trip passes the same place twice): search 3 m back, 10 m ahead.
  double best = 1e18, best_arc = arc_;
  for (double a = std::max(0.0, arc_ - 3); a <= std::min(path_.length(), arc_ + 10); a += 0.25) {
    const double d = (path_.at(a) - p).squaredNorm();
    if (d < best) best = d, best_arc = a;
  }
  arc_ = std::max(arc_, best_arc);
  cross_ = std::sqrt(best);
  const Eigen::Vector2d end = path_.points.back();
  if (arc_ > path_.length() - 1.0 && (end - p).norm() < 1.5) {
    done_ = true;
    return {};
  }
  const Eigen::Vector2d target = path_.at(std::min(path_.length(), arc_ + c_.lookahead));
  const Eigen::Vector2d d = target - p;
  const double alpha = std::remainder(std::atan2(d.y(), d.x()) - yaw, 2 * M_PI);
  // Steering noise: an Ornstein–Uhlenbeck process (τ = 1 s), the operator's small hand corrections.
  noise_ += (-noise_ * dt + c_.steering_noise * std::sqrt(2 * dt) * rng_.normal()) / 1.0;
  // Turn on the spot when the path points behind (hysteresis: start at 70°, stop at 20°).
  if (std::abs(alpha) > 1.2 || (spinning_ && std::abs(alpha) > 0.35)) {
    spinning_ = true;
    return {0.0, std::copysign(0.6, alpha)};
  }
  spinning_ = false;
  double kappa = 0;
  for (double a = arc_; a < std::min(path_.length(), arc_ + 10); a += 2)
    kappa = std::max(kappa, std::abs(path_.curvature_at(a, 4.0)));
  const double v = std::max(c_.min_speed, c_.speed / (1 + c_.curve_slowdown * kappa));
  const double ld = std::max(0.5, d.norm());
  double omega = 2 * v * std::sin(alpha) / ld + noise_;
  omega = std::clamp(omega, -c_.max_omega, c_.max_omega);
  return {v, omega};
}

}  // namespace wiln::sim

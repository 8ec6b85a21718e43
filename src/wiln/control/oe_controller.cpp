#include "wiln/control/oe_controller.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "wiln/core/error.hpp"

namespace wiln::control {

void read_controller_keys(config::Section& s, ControllerConfig& c) {
  c.k = s.number("k", c.k, 1e-6, 100.0);
  c.K_h = s.number("K_h", c.K_h, 1e-6, 100.0);
  c.omega_max = s.number("omega_max", c.omega_max, 1e-6, 100.0);
  c.K_g = s.number("K_g", c.K_g, 0.0, 100.0);
  c.v_nom = s.number("v_nom", c.v_nom, 0.0, 100.0);
  c.v_min = s.number("v_min", c.v_min, 0.0, 100.0);
  c.v_max = s.number("v_max", c.v_max, 1e-6, 100.0);
  c.tau_g = s.number("tau_g", c.tau_g, 1e-4, 100.0);
  c.tau_w = s.number("tau_w", c.tau_w, 1e-3, 1000.0);
  c.curvature_speed = s.flag("curvature_speed", c.curvature_speed);
  c.curvature_gain = s.number("curvature_gain", c.curvature_gain, 0.0, 1000.0);
  c.curvature_lookahead = s.number("curvature_lookahead", c.curvature_lookahead, 0.0, 1000.0);
  c.window_forward = s.number("window_forward", c.window_forward, 0.01, 1000.0);
  c.window_backward = s.number("window_backward", c.window_backward, 0.0, 1000.0);
  c.init_slack = s.number("init_slack", c.init_slack, 0.0, 1000.0);
  c.turn_in_place = s.flag("turn_in_place", c.turn_in_place);
  c.turn_in_place_enter = s.number("turn_in_place_enter", c.turn_in_place_enter, 0.0, std::numbers::pi);
  c.turn_in_place_exit = s.number("turn_in_place_exit", c.turn_in_place_exit, 0.0, std::numbers::pi);
  const std::string h = s.text("heading_from", "pose", {"pose", "positions"});
  c.path.heading = h == "pose" ? HeadingSource::Pose : HeadingSource::Positions;
  c.path.curvature_neighbours = s.integer("curvature_neighbours", c.path.curvature_neighbours, 2, 1000);
  if (c.v_min > c.v_max)
    throw ConfigError("config: '" + s.path() + ".v_min' = " + std::to_string(c.v_min) + " exceeds v_max = " +
                      std::to_string(c.v_max));
  if (c.turn_in_place_exit > c.turn_in_place_enter)
    throw ConfigError("config: '" + s.path() + ".turn_in_place_exit' exceeds turn_in_place_enter");
}

ControllerConfig read_controller_config(config::Section s) {
  ControllerConfig c;
  read_controller_keys(s, c);
  s.finish();
  return c;
}

const char* status_name(ControlStatus s) {
  switch (s) {
    case ControlStatus::Following: return "following";
    case ControlStatus::TurningInPlace: return "turning_in_place";
    case ControlStatus::GoalReached: return "goal_reached";
    case ControlStatus::GoalPassed: return "goal_passed";
    case ControlStatus::SafetyStop: return "safety_stop";
  }
  return "?";
}

OrthogonalExponentialController::OrthogonalExponentialController(ReferencePath path, ControllerConfig config)
    : path_(std::move(path)), c_(config) {
  const bool ok = c_.k > 0 && c_.K_h > 0 && c_.omega_max > 0 && c_.K_g >= 0 && c_.v_nom >= 0 && c_.v_min >= 0 &&
                  c_.v_max > 0 && c_.v_min <= c_.v_max && c_.tau_g > 0 && c_.tau_w > 0 && c_.window_forward > 0 &&
                  c_.window_backward >= 0 && c_.init_slack >= 0 && c_.curvature_gain >= 0 &&
                  c_.curvature_lookahead >= 0 && c_.turn_in_place_exit <= c_.turn_in_place_enter;
  if (!ok) throw Error("OE controller: invalid parameters (k, K_h, ω_m, v_max, τ_g, τ_w > 0; v_min ≤ v_max; …)");
}

void OrthogonalExponentialController::reset(std::optional<double> start_s) {
  last_.reset();
  start_s_ = start_s;
  turning_ = false;
  status_ = ControlStatus::Following;
}

ControlOutput OrthogonalExponentialController::stop(ControlStatus s, const ControlDiagnostics& d) {
  status_ = s;
  last_diag_ = d;
  return {Command{}, s, d};
}

ControlOutput OrthogonalExponentialController::update(const Pose2D& robot) {
  if (!std::isfinite(robot.x) || !std::isfinite(robot.y) || !std::isfinite(robot.yaw))
    throw Error("OE controller: non-finite robot pose");
  if (is_stopped(status_)) return {Command{}, status_, last_diag_};

  const auto& segs = path_.segments();
  Projection p;
  bool segment_start = false;
  if (last_) {
    // No heading gate while turning in place: the heading sweeps through every direction on the spot.
    p = path_.project_local(robot, *last_, c_.window_forward, c_.window_backward, !turning_);
  } else if (start_s_) {
    // Resume: a fake previous projection at the requested arc length.
    const auto& poses = path_.poses();
    const auto it = std::upper_bound(poses.begin(), poses.end(), *start_s_,
                                     [](double s, const PathPose& q) { return s < q.s; });
    Projection prev = path_.anchor(it == poses.begin() ? 0 : static_cast<std::size_t>(it - poses.begin()) - 1);
    prev.s = std::clamp(*start_s_, 0.0, path_.length());
    // No heading gate: the arc length is given (the window holds the leg), and a resume may come in the middle
    // of a turn in place (the repeat resets the controller on every sweep while it waits).
    p = path_.project_local(robot, prev, c_.window_forward, c_.window_backward, false);
    segment_start = true;
  } else {
    p = path_.project_global(robot, c_.init_slack);
    segment_start = true;
  }

  auto diagnostics = [&](const Projection& q) {
    ControlDiagnostics d;
    d.segment = q.segment;
    d.index = q.index;
    d.s = q.s;
    d.x_n = q.x_n;
    d.x_t = q.x_t;
    d.d_g = path_.remaining_in_segment(q);
    d.d_goal = path_.remaining(q);
    d.cross_track = q.cross_track;
    d.nearest_pose_distance = q.nearest_pose_distance;
    d.curvature = path_.poses()[q.index].curvature;
    return d;
  };

  // Segment ends: switch to the next segment, or finish. Only near the end (d_g ≤ τ_w), so that a segment or
  // a path that ends where it starts is not finished at its start.
  for (std::size_t guard = 0; guard < segs.size(); ++guard) {
    const PathSegment& g = segs[p.segment];
    const PathPose& end = path_.poses()[g.end - 1];
    const double dx = robot.x - end.x, dy = robot.y - end.y;
    const double to_end = std::hypot(dx, dy);
    const bool near_end = path_.remaining_in_segment(p) <= c_.tau_w;
    const bool passed = near_end && p.index + 2 >= g.end && p.u >= 1.0 &&
                        dx * std::cos(end.heading) + dy * std::sin(end.heading) > 0;
    const bool last_segment = p.segment + 1 == segs.size();
    if (last_segment) {
      if (near_end && to_end <= c_.tau_g) return stop(ControlStatus::GoalReached, diagnostics(p));
      // Passed the end within τ_w of the path: the path is done (a miss, reported). Farther: a safety stop, as
      // anywhere else on the path.
      if (passed && p.nearest_pose_distance <= c_.tau_w) return stop(ControlStatus::GoalPassed, diagnostics(p));
      break;
    }
    if (!(near_end && (to_end <= c_.tau_g || passed))) break;
    p = path_.project_segment_start(robot, p.segment + 1, c_.window_forward);
    segment_start = true;
  }
  last_ = p;
  start_s_.reset();

  ControlDiagnostics d = diagnostics(p);
  if (p.nearest_pose_distance > c_.tau_w) return stop(ControlStatus::SafetyStop, d);

  const int direction = segs[p.segment].direction;
  const double travel = robot.yaw + (direction < 0 ? std::numbers::pi : 0.0);
  d.theta_e = wrap_angle(p.heading - travel);
  d.phi_c = std::atan(-c_.k * p.x_n * std::exp(-c_.k * p.x_t));
  const double heading_error = d.phi_c + d.theta_e;
  const double omega = std::clamp(c_.K_h * heading_error, -c_.omega_max, c_.omega_max);
  last_diag_ = d;

  if (segment_start && c_.turn_in_place && std::abs(heading_error) > c_.turn_in_place_enter) turning_ = true;
  if (turning_ && std::abs(heading_error) <= c_.turn_in_place_exit) turning_ = false;
  if (turning_) {
    status_ = ControlStatus::TurningInPlace;
    return {Command{0.0, omega}, status_, d};
  }

  // eq. 4: K_g/d_g → ∞ at the end of a segment (exp → 0, then v_min); no NaN when K_g = 0.
  double exponent = c_.K_g > 0 ? c_.K_g / std::max(d.d_g, 1e-9) : 0.0;
  if (c_.curvature_speed) exponent += c_.curvature_gain * path_.mean_abs_curvature_ahead(p, c_.curvature_lookahead);
  const double speed = std::clamp(c_.v_nom * std::exp(-exponent), c_.v_min, c_.v_max);
  status_ = ControlStatus::Following;
  return {Command{direction * speed, omega}, status_, d};
}

}  // namespace wiln::control

#include "wiln/teach_repeat/repeat_session.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include "wiln/core/error.hpp"
#include "wiln/store/map_database.hpp"
#include "wiln/teach_repeat/local_map_source.hpp"

namespace wiln::teach_repeat {

const char* to_string(RepeatState s) {
  switch (s) {
    case RepeatState::WaitingForPose: return "waiting_for_pose";
    case RepeatState::Initializing: return "initializing";
    case RepeatState::Following: return "following";
    case RepeatState::Stopped: return "stopped";
    case RepeatState::NeedsOperator: return "needs_operator";
    case RepeatState::GoalReached: return "goal_reached";
    case RepeatState::GoalPassed: return "goal_passed";
    case RepeatState::Refused: return "refused";
  }
  return "?";
}

namespace {
control::ReferencePath load_path(const std::filesystem::path& db, const std::string& name, const std::string& trajectory,
                        bool from_end, const control::PathOptions& options) {
  store::MapDatabase database(db, store::MapDatabase::Access::ReadOnly);
  (void)database.info(name);  // a clear error naming the known maps when absent
  control::ReferencePath path(database.read_trajectory(name, trajectory), options);
  return from_end ? path.reversed() : path;
}
}  // namespace

struct RepeatSession::State {
  PipelineConfig config;
  Localizer localizer;
  control::OrthogonalExponentialController controller;
  std::unique_ptr<LocalMapSource> map;
  RepeatState state = RepeatState::WaitingForPose;
  std::vector<RepeatEvent> events;
  control::ControlOutput last;
  int good_in_row = 0, attempts = 0;
  double stopped_since = 0;
  std::string stop_cause;
  double last_s = 0;
  std::optional<double> goal_distance;

  State(const PipelineConfig& c, const std::filesystem::path& db, const std::string& name, bool from_end,
        const std::string& trajectory)
      : config(c),
        localizer(LocalizerConfig{c.localizer.prior, c.localizer.icp, c.repeat.checks}),
        controller(load_path(db, name, trajectory, from_end, c.controller.path), c.controller),
        map(open_repeat_map(c, db, name)) {}

  void event(double t, const std::string& kind, const std::string& cause) {
    events.push_back({t, kind, cause, last_s});
  }
};

RepeatSession::RepeatSession(const PipelineConfig& config, const std::filesystem::path& db, const std::string& name,
                             bool from_end, const std::string& trajectory)
    : s_(std::make_unique<State>(config, db, name, from_end, trajectory)) {}
RepeatSession::~RepeatSession() = default;

const control::ReferencePath& RepeatSession::path() const { return s_->controller.path(); }
void RepeatSession::add_imu(const prior::ImuSample& s) { s_->localizer.add_imu(s); }
void RepeatSession::add_wheels(const prior::WheelSample& w) { s_->localizer.add_wheels(w); }
void RepeatSession::add_body_velocity(const prior::BodyVelocity& v) { s_->localizer.add_body_velocity(v); }
bool RepeatSession::prior_ready() const { return s_->localizer.prior_ready(); }
double RepeatSession::prior_newest() const { return s_->localizer.prior_newest(); }
RepeatState RepeatSession::state() const { return s_->state; }
const control::ControlOutput& RepeatSession::last_control() const { return s_->last; }
std::optional<double> RepeatSession::goal_distance() const { return s_->goal_distance; }

std::vector<RepeatEvent> RepeatSession::take_events() {
  std::vector<RepeatEvent> out;
  out.swap(s_->events);
  return out;
}

std::optional<Isometry3> RepeatSession::robot_pose(double t) const {
  if (!s_->localizer.initialized()) return std::nullopt;
  return s_->localizer.robot_pose(t);
}

void RepeatSession::give_pose(const Isometry3& map_robot, double t, std::optional<double> path_s,
                              bool dead_reckoned) {
  auto& s = *s_;
  if (at_goal(s.state)) throw Error(std::string("repeat: the path is done (") + to_string(s.state) + ")");
  if (path_s && !std::isfinite(*path_s)) throw Error("repeat: the given arc length along the path is not finite");
  s.localizer.initialize(map_robot, t, dead_reckoned);
  s.controller.reset(path_s);  // near path_s, or globally from the given pose
  s.state = RepeatState::Initializing;
  s.good_in_row = 0;
  s.attempts = 0;
}

SweepRecord RepeatSession::process_sweep(PointCloud sweep) {
  auto& s = *s_;
  SweepRecord rec;
  const auto t0 = std::chrono::steady_clock::now();
  if (!s.localizer.initialized()) {
    rec.localization.cause = "no pose given yet";
    return rec;
  }
  const double t = sweep.stamp;
  const auto t_ref = std::chrono::steady_clock::now();
  // A gap in the prior at t (lost IMU messages) fails this sweep's localization below, with its cause ("deskew:"
  // or "prior:"), as a localization failure; the map window stays where it was.
  std::shared_ptr<const registration::Reference> reference;
  if (s.localizer.integrator().trajectory().covers(t)) reference = s.map->reference_at(s.localizer.lidar_pose(t));
  rec.reference_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_ref).count();
  rec.localization = s.localizer.localize(sweep, std::move(reference));
  rec.local_map_points = s.map->local_points();
  rec.loaded_cells = s.map->loaded_cells();
  const auto& loc = rec.localization;

  switch (s.state) {
    case RepeatState::Initializing:
      ++s.attempts;
      s.good_in_row = loc.accepted ? s.good_in_row + 1 : 0;
      if (s.good_in_row >= s.config.repeat.init_sweeps) {
        s.state = RepeatState::Following;
        s.event(loc.t, "initialized", "");
      } else if (s.attempts >= s.config.repeat.init_attempts) {
        s.state = RepeatState::Refused;
        std::ostringstream why;
        why << "no " << s.config.repeat.init_sweeps << " consecutive accepted registrations in " << s.attempts
            << " sweeps from the given pose (last: " << (loc.accepted ? "accepted" : loc.cause) << ")";
        s.stop_cause = why.str();
        s.event(loc.t, "refused", s.stop_cause);
      }
      break;
    case RepeatState::Following:
      if (!loc.accepted) {
        s.state = RepeatState::Stopped;
        s.stopped_since = loc.t;
        s.good_in_row = 0;
        s.stop_cause = loc.cause;
        s.event(loc.t, "localization_stop", loc.cause);
      }
      break;
    case RepeatState::Stopped:
      s.good_in_row = loc.accepted ? s.good_in_row + 1 : 0;
      if (s.good_in_row >= s.config.repeat.recover_sweeps) {
        s.state = RepeatState::Following;
        s.event(loc.t, "resumed", "localized again after: " + s.stop_cause);
      } else if (loc.t - s.stopped_since > s.config.repeat.recover_timeout) {
        s.state = RepeatState::NeedsOperator;
        s.event(loc.t, "intervention", "localization failure: " + s.stop_cause);
      }
      break;
    default:
      break;
  }
  rec.processing_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return rec;
}

control::ControlOutput RepeatSession::command(double t) {
  auto& s = *s_;
  if (!s.localizer.initialized() || s.state == RepeatState::WaitingForPose) {
    s.last = {};
    return s.last;
  }
  control::ControlOutput out;
  Isometry3 robot;
  try {
    robot = s.localizer.robot_pose(t);
    out = s.controller.update(robot);
  } catch (const Error& e) {
    // The prior cannot give a pose at t (an IMU gap): stop until it can.
    out = {};
    out.diagnostics = s.last.diagnostics;
    s.last = out;
    return out;
  }
  s.last_s = out.diagnostics.s;
  if (s.state != RepeatState::Following) {
    // Keep the projection fresh for diagnostics, but do not move.
    out.command = {};
    if (s.state == RepeatState::Initializing || s.state == RepeatState::Stopped) s.controller.reset(out.diagnostics.s);
  } else if (out.status == control::ControlStatus::GoalReached || out.status == control::ControlStatus::GoalPassed) {
    const control::Pose2D p = control::planar(robot);
    const control::PathPose& end = s.controller.path().poses().back();
    s.goal_distance = std::hypot(p.x - end.x, p.y - end.y);
    const bool reached = out.status == control::ControlStatus::GoalReached;
    s.state = reached ? RepeatState::GoalReached : RepeatState::GoalPassed;
    std::ostringstream why;
    why << (reached ? "reached, " : "passed the end ") << *s.goal_distance << " m from the last pose";
    s.event(t, "goal", why.str());
  } else if (out.status == control::ControlStatus::SafetyStop) {
    s.state = RepeatState::NeedsOperator;
    std::ostringstream why;
    why << control::status_name(out.status) << ": " << out.diagnostics.nearest_pose_distance
        << " m from the closest reference pose";
    s.event(t, "intervention", why.str());
  }
  s.last = out;
  return out;
}

}  // namespace wiln::teach_repeat

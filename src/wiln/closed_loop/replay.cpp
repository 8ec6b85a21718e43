#include "wiln/closed_loop/replay.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>

#include "wiln/closed_loop/run_support.hpp"
#include "wiln/closed_loop/truth_buffer.hpp"
#include "wiln/control/reference_path.hpp"
#include "wiln/core/error.hpp"
#include "wiln/teach_repeat/repeat_session.hpp"
#include "wiln/teach_repeat/teach_session.hpp"

namespace wiln::closed_loop {

namespace {

// The instant a sweep's last point was taken: the prior must reach it before the sweep can be deskewed.
// Per-point times are seconds relative to the stamp (the recordings' and bag converter's convention); a cloud
// without them, or with values that are not a sweep's offsets, waits only for its stamp.
double sweep_end(const PointCloud& sweep) {
  if (!sweep.has(descriptor::kTime) || sweep.empty()) return sweep.stamp;
  const float m = sweep.descriptor(descriptor::kTime).maxCoeff();
  return std::isfinite(m) && m >= 0 && m < 1.0f ? sweep.stamp + m : sweep.stamp;
}

constexpr double kEndExtrapolation = 0.05;  // s

}  // namespace

struct Replay::State {
  ReplayMode mode;
  ReplayOptions o;
  std::unique_ptr<teach_repeat::TeachSession> teach;
  std::unique_ptr<teach_repeat::RepeatSession> repeat;
  ReplayCounts counts;
  analysis::RunSeries series;
  std::chrono::steady_clock::time_point wall0 = std::chrono::steady_clock::now();

  std::deque<PointCloud> pending;
  std::optional<double> first_imu;
  bool started = false, stopped = false, finished = false;
  // Localize: the recorded robot is farther than τ_w from the path since a safety stop. It drives on (nobody can
  // put it back), so every sweep would stop again: one excursion is one intervention, until it is back on the path.
  bool off_path = false;
  detail::DistanceCounter odometer;  // the distance from the estimated poses (there is no truth to count)

  TruthBuffer truth;
  Isometry3 world_map = Isometry3::Identity();  // teach: the world pose of 𝒢 (the robot at the start)
  ReferenceTrajectory truth_path;               // localize: the teach's true path, when the map has one
  std::optional<control::ReferencePath> true_path;
  std::optional<control::Projection> true_proj;

  double prior_newest() const { return teach ? teach->prior_newest() : repeat->prior_newest(); }
  bool prior_ready() const { return teach ? teach->prior_ready() : repeat->prior_ready(); }

  void step_distance(const Isometry3& map_robot) { odometer.add(map_robot.translation().head<2>()); }

  // Processes every waiting sweep the prior (and, when ground truth is streamed, the truth) covers.
  void drain(bool at_end) {
    while (!pending.empty()) {
      const double end = sweep_end(pending.front());
      // At the end of the recording the last sweep outlives the last IMU sample by up to one IMU period: the
      // prior extrapolates that far (prior::TrajectoryBufferOptions::max_extrapolation, 0.1 s by default).
      const double slack = at_end ? kEndExtrapolation : 0.0;
      const bool covered = prior_ready() && prior_newest() >= end - slack;
      const bool truth_covered = truth.empty() || truth.newest() >= end || at_end;
      if (!covered) {
        if (!at_end && pending.size() <= o.max_pending_sweeps) return;
        ++counts.dropped_uncovered;
        pending.pop_front();
        continue;
      }
      if (!truth_covered && pending.size() <= o.max_pending_sweeps) return;  // truth that ended is not waited for
      PointCloud sweep = std::move(pending.front());
      pending.pop_front();
      process(std::move(sweep));
    }
  }

  void process(PointCloud sweep) {
    if (stopped) {
      ++counts.dropped_after_stop;
      return;
    }
    if (sweep.empty()) {
      ++counts.dropped_empty;
      return;
    }
    if (!started) {
      if (!first_imu || sweep.stamp < *first_imu + o.settle) {
        ++counts.dropped_before_start;
        return;
      }
      start(sweep.stamp);
    }
    ++counts.sweeps_processed;
    if (teach) process_teach(std::move(sweep));
    else process_localize(std::move(sweep));
  }

  void start(double t0) {
    started = true;
    if (teach) {
      if (!truth.empty()) world_map = truth.at(t0);
      teach->start(Isometry3::Identity(), t0);
    } else {
      const auto& path = repeat->path();
      repeat->give_pose(o.initial_pose ? *o.initial_pose : path.trajectory().front().pose, t0);
    }
  }

  void process_teach(PointCloud sweep) {
    auto rec = teach->process_sweep(std::move(sweep));
    detail::end_run_on_map_error(rec);
    const double t = rec.localization.t;
    if (rec.localization.has_pose) step_distance(rec.localization.map_robot);
    analysis::SweepRecord row = detail::sweep_row(rec, t, odometer.total());
    if (!truth.empty()) {
      const auto world_robot = truth.covered(t);
      if (!world_robot) ++counts.sweeps_without_truth;
      else
        detail::add_localization_error(row, rec.localization, world_map.inverse() * *world_robot);
    }
    series.add(row);
  }

  void process_localize(PointCloud sweep) {
    auto rec = repeat->process_sweep(std::move(sweep));
    const double t = rec.localization.t;
    if (rec.localization.has_pose) step_distance(rec.localization.map_robot);
    repeat->command(t);  // the projection and errors at the new pose; the command itself goes nowhere
    const auto& ctl = repeat->last_control();
    analysis::SweepRecord row = detail::sweep_row(rec, t, odometer.total());
    detail::add_controller_errors(row, *repeat);
    if (true_path && !truth.empty()) {
      if (const auto world_robot = truth.covered(t)) {
        const auto tp = control::planar(*world_robot);
        true_proj = detail::project_truth(*true_path, tp, true_proj, ctl.diagnostics,
                                          ctl.status != control::ControlStatus::TurningInPlace);
        row.cross_track_true = true_proj->cross_track;
        detail::add_localization_error(
            row, rec.localization,
            detail::truth_in_local_map(repeat->path().trajectory(), truth_path, ctl.diagnostics.index, *world_robot));
      } else {
        ++counts.sweeps_without_truth;
      }
    }
    series.add(row);
    for (const auto& e : repeat->take_events()) {
      if (e.kind == "goal") stopped = true;
      if (e.kind == "localization_stop") series.add_localization_stop(e.cause, odometer.total());
      if (e.kind != "refused" && e.kind != "intervention") continue;
      const bool safety_stop = e.kind == "intervention" && e.cause.rfind(control::status_name(control::ControlStatus::SafetyStop), 0) == 0;
      if (safety_stop && off_path) {  // the same excursion: the pipeline gets its pose again, nothing is counted
        regive_pose(t, ctl.diagnostics.s, rec);
        continue;
      }
      off_path = safety_stop;
      series.add_intervention(e.kind == "refused" ? "initialization refused: " + e.cause : e.cause, odometer.total());
      if (static_cast<int>(series.interventions.size()) >= o.max_interventions) {
        stopped = true;
        break;
      }
      // No operator can put a recorded robot back: the pipeline gets its own dead-reckoned pose again.
      // Near where it stopped on the path (a round trip's legs overlap: a global projection could pick the
      // other leg).
      regive_pose(t, ctl.diagnostics.s, rec);
    }
    // Back within τ_w of the path and following: a later safety stop is a new excursion.
    if (off_path && repeat->state() == teach_repeat::RepeatState::Following &&
        !control::is_stopped(repeat->last_control().status))
      off_path = false;
  }

  // Its own estimate, not an operator's: the jump bound keeps the widening the prior has accumulated since the
  // last accepted registration (Localizer::initialize's dead_reckoned).
  void regive_pose(double t, double s, const teach_repeat::SweepRecord& rec) {
    const auto pose = repeat->robot_pose(t);
    if (pose) repeat->give_pose(*pose, t, s, /*dead_reckoned=*/true);
    else if (rec.localization.has_pose) repeat->give_pose(rec.localization.map_robot, t, s, /*dead_reckoned=*/true);
  }
};

Replay::Replay(ReplayMode mode, const teach_repeat::PipelineConfig& pipeline, const ReplayOptions& options)
    : s_(std::make_unique<State>()) {
  s_->mode = mode;
  s_->o = options;
  if (options.db.empty()) throw Error("replay: no map database given");
  if (options.map_name.empty()) throw Error("replay: no map name given");
  if (!(options.settle >= 0)) throw Error("replay: settle time must be ≥ 0");
  if (options.max_interventions < 1) throw Error("replay: max_interventions must be ≥ 1");
  if (mode == ReplayMode::Teach) {
    s_->teach = std::make_unique<teach_repeat::TeachSession>(pipeline, options.db, options.map_name, options.metadata,
                                                             options.replace);
  } else {
    {
      store::MapDatabase db(options.db, store::MapDatabase::Access::ReadOnly);
      const auto names = db.trajectories(options.map_name);
      if (std::find(names.begin(), names.end(), kTruthTrajectory) != names.end())
        s_->truth_path = db.read_trajectory(options.map_name, kTruthTrajectory);
    }
    s_->repeat = std::make_unique<teach_repeat::RepeatSession>(pipeline, options.db, options.map_name, options.from_end);
    if (!s_->truth_path.empty()) {
      if (options.from_end) s_->truth_path = reversed(s_->truth_path);
      if (s_->truth_path.size() != s_->repeat->path().trajectory().size())
        throw Error("replay: map '" + options.map_name + "': its ground-truth trajectory does not match its path");
      s_->true_path.emplace(s_->truth_path);
    }
  }
  s_->series.run_id = options.run_id.empty() ? (mode == ReplayMode::Teach ? "teach " : "localize ") + options.map_name
                                             : options.run_id;
  s_->series.path = options.path_label.empty() ? options.map_name : options.path_label;
  s_->series.condition = options.condition.empty() ? "recorded" : options.condition;
}

Replay::~Replay() = default;

void Replay::add_imu(const prior::ImuSample& s) {
  if (!s_->first_imu) s_->first_imu = s.t;
  if (s_->teach) s_->teach->add_imu(s);
  else s_->repeat->add_imu(s);
  if (!s_->pending.empty()) s_->drain(false);
}

void Replay::add_wheels(const prior::WheelSample& w) {
  if (s_->teach) s_->teach->add_wheels(w);
  else s_->repeat->add_wheels(w);
}

void Replay::add_body_velocity(const prior::BodyVelocity& v) {
  if (s_->teach) s_->teach->add_body_velocity(v);
  else s_->repeat->add_body_velocity(v);
}

void Replay::add_truth(double t, const Isometry3& world_robot) {
  s_->truth.add(t, world_robot);
  if (!s_->pending.empty()) s_->drain(false);
}

void Replay::add_sweep(PointCloud sweep) {
  if (s_->finished) throw Error("replay: add_sweep after finish()");
  ++s_->counts.sweeps_received;
  s_->pending.push_back(std::move(sweep));
  s_->drain(false);
}

RunOutcome Replay::finish() {
  if (s_->finished) throw Error("replay: finish() called twice");
  s_->drain(true);
  s_->finished = true;
  if (s_->teach) {
    const bool truth = !s_->truth.empty();
    detail::end_run_on_map_error(*s_->teach);
    s_->teach->finish([&](const ReferenceTrajectory& x_ref) {
      std::vector<std::pair<std::string, ReferenceTrajectory>> extra;
      if (!truth) return extra;
      ReferenceTrajectory gt = x_ref;
      for (auto& p : gt) {
        const auto world_robot = s_->truth.covered(p.t);
        if (!world_robot) return extra;  // the truth does not cover the whole path: none rather than a frozen one
        p.pose = *world_robot;
      }
      extra.emplace_back(kTruthTrajectory, std::move(gt));
      s_->counts.truth_path_saved = true;
      return extra;
    });
    s_->series.completed = s_->counts.sweeps_processed > 0;
  } else {
    s_->series.completed = teach_repeat::at_goal(s_->repeat->state());
    if (const auto g = s_->repeat->goal_distance()) s_->series.goal_distance_m = *g;
  }
  return detail::finish_run(s_->series, s_->o.out, s_->o.map_name, s_->wall0);
}

const ReplayCounts& Replay::counts() const { return s_->counts; }

}  // namespace wiln::closed_loop

#include "wiln/closed_loop/closed_loop.hpp"
#include "wiln/closed_loop/recording_replay.hpp"
#include "wiln/closed_loop/run_support.hpp"
#include "wiln/closed_loop/truth_buffer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>

#include "wiln/control/reference_path.hpp"
#include "wiln/core/error.hpp"
#include "wiln/sim/operator.hpp"
#include "wiln/sim/rng.hpp"
#include "wiln/sim/simulator.hpp"
#include "wiln/sim/weather.hpp"
#include "wiln/sim/world_io.hpp"
#include "wiln/store/map_database.hpp"
#include "wiln/teach_repeat/repeat_session.hpp"
#include "wiln/teach_repeat/teach_session.hpp"

namespace wiln::closed_loop {

using detail::finish_run;
using detail::add_localization_error;
using detail::add_controller_errors;
using detail::project_truth;
using detail::sweep_row;
using detail::end_run_on_map_error;
using detail::truth_in_local_map;

namespace {

constexpr double kControlDt = 0.05;  // commands at 20 Hz (issue 6: ≥ 10 Hz)
constexpr double kSettle = 1.0;      // s at rest before starting: the Madgwick filter's init window

prior::ImuSample to_prior(const sim::ImuSample& s) { return {s.t, s.gyro, s.accel}; }
prior::WheelSample to_prior(const sim::WheelSample& w) { return {w.t, w.left, w.right}; }

// Feeds one step's IMU and wheel samples in time order (a wheel sample before the IMU sample of its time).
template <class Session>
void feed(Session& session, const sim::StepOutput& out) {
  std::size_t w = 0;
  for (const auto& imu : out.imu) {
    while (w < out.wheels.size() && out.wheels[w].t <= imu.t) session.add_wheels(to_prior(out.wheels[w++]));
    session.add_imu(to_prior(imu));
  }
  while (w < out.wheels.size()) session.add_wheels(to_prior(out.wheels[w++]));
}

sim::World prepared_world(const sim::World& base, double days_after, const sim::SimConfig& sim) {
  sim::World w = base;
  if (days_after > 0) sim::apply_accumulation(w, days_after, sim.weather);
  return w;
}

// The pipeline must use the robot's real extrinsics and geometry.
teach_repeat::PipelineConfig with_sim_extrinsics(const teach_repeat::PipelineConfig& p, const sim::Simulator& s) {
  return with_robot_geometry(p, s.lidar().extrinsic(), s.imu_extrinsic(), s.config().vehicle.track_width);
}

std::string weather_name(const sim::SimConfig& sim, double days) {
  std::ostringstream o;
  o << sim.weather.precipitation;
  if (days > 0) o << ", " << days << " days of accumulation";
  return o.str();
}

}  // namespace

RunOutcome run_teach(const sim::World& base, const sim::SimConfig& sim_config,
                     const teach_repeat::PipelineConfig& pipeline_in, const TeachRunOptions& o,
                     std::shared_ptr<const sim::Scene> scene) {
  if (o.db.empty()) throw Error("teach: no map database given");
  const std::string name = o.map_name.empty() ? o.path : o.map_name;
  sim::World world = prepared_world(base, o.days_after, sim_config);
  if (o.days_after > 0) scene = nullptr;  // the snow changed the geometry
  const sim::Path path = world.paths.drive_path(o.path);
  sim::Simulator simulator(world, sim_config, o.seed, scene);
  const Eigen::Vector2d start = path.points.front();
  simulator.reset(start.x(), start.y(), path.heading_at(0.5));
  const auto pipeline = with_sim_extrinsics(pipeline_in, simulator);

  store::MapMetadata meta;
  meta.cell_size = pipeline.mapping.cell_size;
  meta.sensor = "Robosense RS-32 (wiln simulator)";
  meta.config_yaml = pipeline.yaml;
  meta.extra = {{"source", "wiln simulator"},
                {"world_seed", std::to_string(world.seed)},
                {"world_hash", sim::hex64(world.hash())},
                {"path", o.path},
                {"weather", weather_name(sim_config, o.days_after)},
                {"sensor_seed", std::to_string(o.seed)}};
  teach_repeat::TeachSession teach(pipeline, o.db, name, meta, o.replace);
  sim::Operator op(path, sim_config.op, o.seed);

  analysis::RunSeries series;
  series.run_id = "teach " + name;
  series.path = o.path;
  series.condition = weather_name(sim_config, o.days_after);
  TruthBuffer truth;
  Isometry3 world_map = Isometry3::Identity();
  std::vector<std::pair<double, Isometry3>> truth_at_sweeps;
  const auto wall0 = std::chrono::steady_clock::now();
  const double limit = o.duration > 0 ? o.duration + kSettle : 3.0 * path.length() / sim_config.op.min_speed + 60;
  detail::DistanceCounter odometer(0.0);  // the true path: no jitter to filter out
  odometer.add(Eigen::Vector2d(simulator.vehicle().x, simulator.vehicle().y));
  double next_progress = 0;

  while (simulator.time() < limit && !op.done()) {
    sim::Command cmd;
    if (simulator.time() >= kSettle && teach.started()) {
      const auto& v = simulator.vehicle();
      cmd = op.command(v.x, v.y, v.yaw, kControlDt);
    }
    sim::StepOutput out = simulator.step(kControlDt, cmd);
    truth.add_all(out.truth);
    feed(teach, out);
    if (!teach.started() && simulator.time() >= kSettle && teach.prior_ready()) {
      const double t0 = teach.prior_newest();
      world_map = truth.at(t0);  // 𝒢 = the robot frame at the start
      teach.start(Isometry3::Identity(), t0);
    }
    const Eigen::Vector2d p(simulator.vehicle().x, simulator.vehicle().y);
    odometer.add(p);
    for (auto& sweep : out.sweeps) {
      if (!teach.started()) continue;
      auto rec = teach.process_sweep(std::move(sweep));
      end_run_on_map_error(rec);
      const double t = rec.localization.t;
      analysis::SweepRecord row = sweep_row(rec, t, odometer.total());
      add_localization_error(row, rec.localization, world_map.inverse() * truth.at(t));
      series.add(row);
    }
    for (const auto& e : out.events)
      if (e.kind == "collision") series.collisions++;
    if (o.progress && simulator.time() >= next_progress) {
      o.progress(std::min(1.0, op.progress() / path.length()), "teach " + name);
      next_progress += 1.0;
    }
  }

  end_run_on_map_error(teach);
  // The ground truth of every kept reference pose (world frame), for the repeat's error measures.
  teach.finish([&](const ReferenceTrajectory& x_ref) {
    ReferenceTrajectory gt = x_ref;
    for (auto& p : gt) p.pose = truth.at(p.t);
    return std::vector<std::pair<std::string, ReferenceTrajectory>>{{kTruthTrajectory, gt}};
  });
  series.completed = op.done();
  return finish_run(series, o.out, name, wall0);
}

}  // namespace wiln::closed_loop

namespace wiln::closed_loop {

namespace {

Isometry3 planar_perturbed(const Isometry3& T, sim::Rng& rng, double sigma_xy, double sigma_yaw) {
  Isometry3 out = T;
  out.translation().x() += sigma_xy * rng.normal();
  out.translation().y() += sigma_xy * rng.normal();
  out.linear() = Eigen::AngleAxisd(sigma_yaw * rng.normal(), Eigen::Vector3d::UnitZ()).toRotationMatrix() * T.linear();
  return out;
}

}  // namespace

RunOutcome run_repeat(const sim::World& base, const sim::SimConfig& sim_config,
                      const teach_repeat::PipelineConfig& pipeline_in, const RepeatRunOptions& o,
                      std::shared_ptr<const sim::Scene> scene) {
  if (o.db.empty()) throw Error("repeat: no map database given");
  if (o.map_name.empty()) throw Error("repeat: no map name given");
  ReferenceTrajectory truth_path;
  {
    store::MapDatabase db(o.db, store::MapDatabase::Access::ReadOnly);
    const auto info = db.info(o.map_name);
    const auto seed = info.metadata.extra.find("world_seed");
    if (seed == info.metadata.extra.end())
      throw Error("repeat: map '" + o.map_name + "' was not taught in the simulator (no world_seed): a closed-loop "
                  "repeat needs the simulated world it was taught in");
    if (seed->second != std::to_string(base.seed))
      throw Error("repeat: map '" + o.map_name + "' was taught in world seed " + seed->second +
                  ", this world has seed " + std::to_string(base.seed));
    truth_path = db.read_trajectory(o.map_name, kTruthTrajectory);
  }
  if (o.from_end) truth_path = reversed(truth_path);  // as the path is (index i: the same instant)

  sim::World world = prepared_world(base, o.days_after, sim_config);
  if (o.days_after > 0) scene = nullptr;
  sim::Simulator simulator(world, sim_config, o.seed, scene);
  const auto pipeline = with_sim_extrinsics(pipeline_in, simulator);
  teach_repeat::RepeatSession repeat(pipeline, o.db, o.map_name, o.from_end);
  const control::ReferencePath& path = repeat.path();
  if (path.trajectory().size() != truth_path.size())
    throw Error("repeat: map '" + o.map_name + "': its ground-truth trajectory does not match its path");
  const control::ReferencePath true_path(truth_path);
  sim::Rng rng(o.seed, 77);

  auto place = [&](std::size_t i) {
    const Isometry3 at = planar_perturbed(truth_path[i].pose, rng, o.marker_error_translation, o.marker_error_yaw);
    const auto p = control::planar(at);
    return p;
  };
  {
    const auto p = place(0);
    simulator.reset(p.x, p.y, p.yaw);
  }

  analysis::RunSeries series;
  series.run_id = std::string("repeat ") + o.map_name + (o.from_end ? " (from its end)" : "");
  series.path = o.map_name + (o.from_end ? "'" : "");
  series.condition = weather_name(sim_config, o.days_after);
  TruthBuffer truth;
  const auto wall0 = std::chrono::steady_clock::now();
  // Three times the path at v_min (a robot pinned against a tree while "following" must not run for ever; v_min
  // may be configured 0, then 0.1 m/s).
  const double limit = kSettle + 3.0 * path.length() / std::max(pipeline.controller.v_min, 0.1) + 120;
  detail::DistanceCounter odometer(0.0);  // the true path: no jitter to filter out
  odometer.add(Eigen::Vector2d(simulator.vehicle().x, simulator.vehicle().y));
  double next_progress = 0, resume_at = -1;
  bool pose_given = false;
  std::optional<control::Projection> true_proj;
  std::size_t pending_reposition = SIZE_MAX;
  bool done = false;

  while (simulator.time() < limit && !done) {
    sim::Command cmd;
    const double now = simulator.time();
    if (pose_given) {
      const auto out = repeat.command(now);
      cmd = {out.command.v, out.command.omega};
    }
    sim::StepOutput out = simulator.step(kControlDt, cmd);
    truth.add_all(out.truth);
    feed(repeat, out);
    const Isometry3 true_pose = truth.at(simulator.time());
    const auto tp = control::planar(true_pose);
    const auto& last = repeat.last_control();
    true_proj = project_truth(true_path, tp, true_proj, last.diagnostics,
                              last.status != control::ControlStatus::TurningInPlace);

    // The operator gives the pose after the settle time, and again after repositioning.
    if (!pose_given && simulator.time() >= kSettle && repeat.prior_ready() && simulator.time() >= resume_at) {
      const std::size_t i = pending_reposition == SIZE_MAX ? 0 : pending_reposition;
      const Isometry3 given = pending_reposition == SIZE_MAX ? path.trajectory()[i].pose * o.given_pose_offset
                                                             : path.trajectory()[i].pose;
      // After a reposition the operator knows where along the path the robot stands (a round trip's legs
      // overlap: a global projection could pick the other leg).
      std::optional<double> along;
      if (pending_reposition != SIZE_MAX) along = path.poses()[i].s;
      repeat.give_pose(given, repeat.prior_newest(), along);
      pose_given = true;
      pending_reposition = SIZE_MAX;
    }
    const Eigen::Vector2d p(simulator.vehicle().x, simulator.vehicle().y);
    odometer.add(p);

    for (auto& sweep : out.sweeps) {
      if (!pose_given) continue;
      auto rec = repeat.process_sweep(std::move(sweep));
      const double t = rec.localization.t;
      const auto& ctl = repeat.last_control();
      analysis::SweepRecord row = sweep_row(rec, t, odometer.total());
      add_controller_errors(row, repeat);
      row.cross_track_true = true_proj->cross_track;
      add_localization_error(row, rec.localization,
                             truth_in_local_map(path.trajectory(), truth_path, ctl.diagnostics.index, truth.at(t)));
      series.add(row);
    }
    for (const auto& e : out.events)
      if (e.kind == "collision") series.collisions++;
    for (const auto& e : repeat.take_events()) {
      if (e.kind == "goal") done = true;
      if (e.kind == "localization_stop") series.add_localization_stop(e.cause, odometer.total());
      if (e.kind == "refused" || e.kind == "intervention") {
        // The operator walks up, puts the robot back on the path where it stopped (the true taught pose
        // nearest to it) and gives its pose again, as the report's operators did.
        series.add_intervention(e.kind == "refused" ? "initialization refused: " + e.cause : e.cause, odometer.total());
        if (static_cast<int>(series.interventions.size()) >= o.max_interventions) {
          done = true;
          break;
        }
        std::size_t j = true_proj->nearest_pose;
        const auto q = place(j);
        simulator.teleport(q.x, q.y, q.yaw);
        odometer.jump_to(Eigen::Vector2d(q.x, q.y));  // the operator carried it: not distance driven
        true_proj = true_path.anchor(j);
        pending_reposition = j;
        pose_given = false;
        resume_at = simulator.time() + o.operator_delay;
      }
    }
    if (o.progress && simulator.time() >= next_progress) {
      o.progress(std::clamp(true_proj->s / std::max(path.length(), 1e-9), 0.0, 1.0), series.run_id);
      next_progress += 1.0;
    }
  }
  series.completed = teach_repeat::at_goal(repeat.state());
  if (const auto g = repeat.goal_distance()) series.goal_distance_m = *g;
  return finish_run(series, o.out, o.map_name, wall0);
}

}  // namespace wiln::closed_loop

#include "wiln/closed_loop/run_support.hpp"

#include <cmath>

#include <Eigen/Geometry>

#include "wiln/core/error.hpp"

namespace wiln::closed_loop::detail {

control::Projection project_truth(const control::ReferencePath& true_path, const control::Pose2D& robot,
                                  const std::optional<control::Projection>& previous,
                                  const control::ControlDiagnostics& controller, bool gate_heading) {
  constexpr double kForward = 3.0, kBackward = 1.0;  // m of path searched around the previous projection
  if (!previous) return true_path.project_global(robot, 0.5);
  const auto& segments = true_path.segments();
  if (previous->segment == controller.segment || controller.segment >= segments.size())
    return true_path.project_local(robot, *previous, kForward, kBackward, gate_heading);
  // The controller moved to another segment: search the true path around the pose it projects on (the true
  // path holds the truth at the reference path's poses, so indices correspond).
  return true_path.project_local(robot, true_path.anchor(controller.index, controller.segment), kForward,
                                 kBackward, gate_heading);
}

void add_controller_errors(analysis::SweepRecord& row, const teach_repeat::RepeatSession& repeat) {
  const auto state = repeat.state();
  if (state != teach_repeat::RepeatState::Following && !teach_repeat::at_goal(state)) return;
  const auto& d = repeat.last_control().diagnostics;
  row.cross_track = d.cross_track;
  row.heading_error = d.theta_e;
}

void end_run_on_map_error(const teach_repeat::SweepRecord& rec) {
  if (!rec.map_error.empty()) throw Error("teach: " + rec.map_error);
}

void end_run_on_map_error(teach_repeat::TeachSession& teach) {
  if (auto failure = teach.wait_for_map()) throw Error("teach: " + *failure);
}

analysis::SweepRecord sweep_row(const teach_repeat::SweepRecord& rec, double t, double distance) {
  analysis::SweepRecord row;
  row.t = t;
  row.distance = distance;
  row.accepted = rec.localization.accepted ? 1 : 0;
  if (rec.localization.icp.iterations > 0) {
    row.icp_iterations = rec.localization.icp.iterations;
    row.icp_residual = rec.localization.icp.residual;
    row.icp_overlap = rec.localization.icp.overlap;
  }
  row.processing_ms = rec.processing_ms;
  row.map_update_ms = rec.map_update_ms;
  row.local_map_points = static_cast<double>(rec.local_map_points);
  return row;
}

RunOutcome finish_run(const analysis::RunSeries& series, const std::filesystem::path& out, const std::string& map,
                      std::chrono::steady_clock::time_point wall0) {
  RunOutcome outcome;
  outcome.summary = series.summary();
  outcome.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  outcome.map_name = map;
  outcome.folder = out;
  if (!out.empty()) {
    std::filesystem::create_directories(out);
    analysis::write_series_csv(out / "sweeps.csv", series);
    analysis::write_summary_json(out / "summary.json", outcome.summary);
  }
  outcome.series = series;
  return outcome;
}

}  // namespace wiln::closed_loop::detail

#pragma once
// What the simulator's closed loop and the replays of recordings share: one sweep's row of the run series,
// the run folder, and the ground-truth conventions of closed_loop.hpp. Internal to closed_loop.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <optional>
#include <string>

#include "wiln/analysis/run_series.hpp"
#include "wiln/control/oe_controller.hpp"
#include "wiln/control/reference_path.hpp"
#include "wiln/closed_loop/closed_loop.hpp"
#include "wiln/core/reference_path.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/teach_repeat/repeat_session.hpp"
#include "wiln/teach_repeat/session.hpp"
#include "wiln/teach_repeat/teach_session.hpp"

namespace wiln::closed_loop::detail {

// Distance driven in the plane, counted in steps of at least `step` (d_ref): an estimated pose's jitter on a
// robot at rest (millimetres per sweep) would otherwise add up to metres over a long stop. `jump_to` moves the
// robot without counting (an operator carrying it).
class DistanceCounter {
 public:
  explicit DistanceCounter(double step = 0.05) : step_(step) {}
  void add(const Eigen::Vector2d& p) {
    if (!last_) {
      last_ = p;
      return;
    }
    const double d = (p - *last_).norm();
    if (d < step_) return;
    total_ += d;
    last_ = p;
  }
  void jump_to(const Eigen::Vector2d& p) { last_ = p; }
  double total() const { return total_; }

 private:
  double step_;
  std::optional<Eigen::Vector2d> last_;
  double total_ = 0;
};

inline double pose_distance(const Isometry3& a, const Isometry3& b) {
  return (a.translation() - b.translation()).norm();
}

// The localization error of a sweep against the true pose in the map frame, into the row; none when the sweep
// has no pose (deskew or the prior failed: map_robot is then not an estimate).
inline void add_localization_error(analysis::SweepRecord& row, const teach_repeat::SweepLocalization& loc,
                                   const Isometry3& true_map_robot) {
  if (loc.has_pose) row.localization_error = pose_distance(loc.map_robot, true_map_robot);
}

// A repeat's true pose in the map's local frame at the reference pose the controller is on (closed_loop.hpp):
// where the teach believed that place was. `truth_path[i]` and `path[i]` are the same instant of the teach.
inline Isometry3 truth_in_local_map(const ReferenceTrajectory& path, const ReferenceTrajectory& truth_path,
                                    std::size_t index, const Isometry3& world_robot) {
  const std::size_t i = std::min(index, truth_path.size() - 1);
  return path[i].pose * truth_path[i].pose.inverse() * world_robot;
}

// The true pose projected on the taught true path, tracked from its previous projection and kept on the
// segment the controller follows: a round trip's two passes overlap, and a projection left on the first pass
// would measure the second against it (ending a from-the-end repeat of C with a 1 m "error" at the goal).
// `gate_heading` as the controller's (off while it turns the robot in place).
control::Projection project_truth(const control::ReferencePath& true_path, const control::Pose2D& robot,
                                  const std::optional<control::Projection>& previous,
                                  const control::ControlDiagnostics& controller, bool gate_heading = true);

// The controller's cross-track and heading errors into the row, when they describe the robot's pose: while
// following the path or at the goal (not while initializing, stopped or waiting for the operator, when the
// controller's last projection is from before).
void add_controller_errors(analysis::SweepRecord& row, const teach_repeat::RepeatSession& repeat);

// The per-sweep CSV row of a processed sweep (localization, ICP, costs); the caller adds the errors it knows.
analysis::SweepRecord sweep_row(const teach_repeat::SweepRecord& rec, double t, double distance);

// A teach whose map cannot be updated (the database failing) ends the run: after a record that says so, and
// before finish() would commit a map missing a scan (it stays marked incomplete). Throws wiln::Error.
void end_run_on_map_error(const teach_repeat::SweepRecord& rec);
void end_run_on_map_error(teach_repeat::TeachSession& teach);

// Summary, wall time, and (when `out` is set) the run folder: sweeps.csv and summary.json.
RunOutcome finish_run(const analysis::RunSeries& series, const std::filesystem::path& out, const std::string& map,
                      std::chrono::steady_clock::time_point wall0);

}  // namespace wiln::closed_loop::detail

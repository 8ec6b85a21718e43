#pragma once
// The repeat phase (report §3.4–3.5, Fig. 6 in red): the map and the reference path are loaded from the
// database, the voxel manager keeps the local map around the robot (read-only: no map update in repeat, as
// the report chose), every sweep is localized, and the orthogonal-exponential controller steers along x_ref.
//
// States. WaitingForPose → (operator-given pose) Initializing → Following ⇄ Stopped → NeedsOperator, and
// GoalReached / GoalPassed / Refused at the end. A localization failure (ICP checker failure, overlap below the floor, a jump
// between prior and ICP beyond the bound) stops the robot at once; `recover_sweeps` good sweeps in a row resume
// it, otherwise the session asks for an operator (an intervention), who gives a pose again. The controller's
// safety stop (τ_w) also needs the operator.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "wiln/control/oe_controller.hpp"
#include "wiln/control/reference_path.hpp"
#include "wiln/prior/samples.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"
#include "wiln/teach_repeat/session.hpp"

namespace wiln::teach_repeat {

// GoalReached: stopped within τ_g of the path's last pose. GoalPassed: stopped at the end having crossed its
// normal line farther than τ_g from it (within τ_w, or it would have been a safety stop): the path is done, the
// miss is reported (goal_distance()), and no operator is needed — it is not an intervention.
enum class RepeatState { WaitingForPose, Initializing, Following, Stopped, NeedsOperator, GoalReached, GoalPassed, Refused };
inline bool at_goal(RepeatState s) { return s == RepeatState::GoalReached || s == RepeatState::GoalPassed; }
const char* to_string(RepeatState s);

struct RepeatEvent {
  double t = 0;
  std::string kind;   // "initialized", "localization_stop", "resumed", "intervention", "refused", "goal" (reached or passed)
  std::string cause;
  double s = 0;       // arc length along the path where it happened
};

class RepeatSession {
 public:
  // Loads map `name` and its trajectory `trajectory` from `db` (from its end, reversed, if from_end).
  RepeatSession(const PipelineConfig& config, const std::filesystem::path& db, const std::string& name,
                bool from_end, const std::string& trajectory = "path");
  ~RepeatSession();
  RepeatSession(const RepeatSession&) = delete;
  RepeatSession& operator=(const RepeatSession&) = delete;

  const control::ReferencePath& path() const;
  void add_imu(const prior::ImuSample& s);
  void add_wheels(const prior::WheelSample& w);
  void add_body_velocity(const prior::BodyVelocity& v);  // wheel odometry as a twist (recordings, bags)
  bool prior_ready() const;
  double prior_newest() const;

  // The operator's pose of the robot in the map at t (the report's markers); starts Initializing. `path_s`:
  // where along the path the robot stands (after a reposition: where it stopped), so that the controller
  // projects near it; without it, the projection is global (the earliest pass of the path near the pose: on a
  // round trip whose legs overlap that is the first leg). `dead_reckoned`: Localizer::initialize's.
  void give_pose(const Isometry3& map_robot, double t, std::optional<double> path_s = {}, bool dead_reckoned = false);
  SweepRecord process_sweep(PointCloud sweep);
  // The command for time t (zero unless Following). Also applies the controller's stops.
  control::ControlOutput command(double t);
  std::optional<Isometry3> robot_pose(double t) const;  // nullopt before a pose was given

  RepeatState state() const;
  std::vector<RepeatEvent> take_events();
  const control::ControlOutput& last_control() const;
  // Planar distance from the robot to the path's last pose when the repeat stopped at the goal (at_goal(state())).
  std::optional<double> goal_distance() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace wiln::teach_repeat

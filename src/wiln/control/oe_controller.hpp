#pragma once
// The orthogonal-exponential (OE) path-following controller of the report §3.5 (eqs. 3–4; Huskić et al. 2017,
// GeRoNa), with the report's angular gain K_h and the clamps it adds (ALGORITHMS.md §8):
//
//   φ_c = atan(−k·x_n·exp(−k·x_t))                       (3)
//   v   = v_nom·exp(−K_g/d_g), clamped to [v_min, v_max]  (4, linear)
//   ω   = K_h·(φ_c + θ_e), clamped to [−ω_m, ω_m]         (4, angular)
//
// Signs. θ_e = θ_t − θ_travel (wrapped), where θ_t is the path heading at the projection (direction of travel)
// and θ_travel the robot's direction of travel: its yaw, or yaw + π on a segment driven backwards (where the
// command's v is negative). x_n > 0 is left of the path. A robot left of the path (x_n > 0) gets φ_c < 0, i.e.
// aims to the right of θ_t; linearized, ẍ_n + K_h·ẋ_n + K_h·k·v·x_n = 0, overdamped (ζ = 1.12) at the
// Table 1 values and v = 1.5 m/s. On a curve of curvature κ the steady offset is
// x_n = −tan(v·κ/K_h)/k (12 cm outside a 10 m circle at 1.5 m/s).
//
// Segments (split where the teach reversed or turned in place): the projection stays in the current segment;
// on reaching its end (within τ_g, or past it) the controller switches to the next. d_g in eq. 4 is the arc
// length to the end of the current segment (the robot slows before a reversal as before the goal; for a
// single-segment path it is the report's distance to the goal). The goal is reached within τ_g of the last
// pose. Stops (zero command, latched until reset()):
//   GoalReached — within τ_g of the end;
//   GoalPassed  — crossed the end's normal line farther than τ_g from it but within τ_w of the path (the report
//                 would drive on until τ_w); farther than τ_w it is a SafetyStop like anywhere else;
//   SafetyStop  — the closest reference pose is farther than τ_w (§3.5).
// TurningInPlace (v = 0) is wiln's addition for in-place turns, which OE cannot follow at v ≥ v_min (§5.4): at
// the start of a segment (and at initialization), while |φ_c + θ_e| > turn_in_place_enter.
#include <cstdint>
#include <optional>
#include <string>

#include "wiln/control/planar.hpp"
#include "wiln/control/reference_path.hpp"
#include "wiln/core/config.hpp"

namespace wiln::control {

struct ControllerConfig {
  // Table 1, path-following.
  double k = 0.4;          // regulator path convergence (eq. 3)
  double K_h = 3.0;        // compensation angular speed command (eq. 4)
  double omega_max = 1.0;  // ω_m, rad/s
  double K_g = 0.5;        // goal position factor, m
  double v_nom = 1.5;      // m/s
  double v_min = 0.5;      // m/s
  double v_max = 1.5;      // m/s
  double tau_g = 0.15;     // goal tolerance, m
  double tau_w = 1.0;      // waypoint (safety) tolerance, m
  // GeRoNa's curvature speed term, off as in the report (§3.5): v = v_nom·exp(−(K_g/d_g + gain·mean|κ|)), the
  // mean over `curvature_lookahead` metres ahead.
  bool curvature_speed = false;
  double curvature_gain = 1.0;       // m
  double curvature_lookahead = 2.0;  // m
  // Projection search window (arc length around the previous projection) and initialization tie slack.
  double window_forward = 3.0;   // m per update: > ICP jumps (≤ 0.5 m, §6.1) plus a sweep of motion
  double window_backward = 1.0;  // m
  double init_slack = 0.5;       // m
  // In-place alignment at segment starts.
  bool turn_in_place = true;
  double turn_in_place_enter = 0.5;  // rad (the recorder's in-place turn threshold)
  double turn_in_place_exit = 0.1;   // rad
  PathOptions path;  // how ReferencePath computes θ_t and κ
};

// Reads the keys (names as in the report: k, K_h, omega_max, K_g, v_nom, …) without finishing the section.
void read_controller_keys(config::Section& section, ControllerConfig& config);
// Reads the `path_following` section and rejects any other key. v_min > v_max is a ConfigError.
ControllerConfig read_controller_config(config::Section section);

enum class ControlStatus : std::uint8_t { Following, TurningInPlace, GoalReached, GoalPassed, SafetyStop };
const char* status_name(ControlStatus s);
inline bool is_stopped(ControlStatus s) { return s >= ControlStatus::GoalReached; }

struct Command {
  double v = 0;      // v_x, m/s (negative when driving backwards)
  double omega = 0;  // ω, rad/s
};

struct ControlDiagnostics {
  std::size_t segment = 0;       // index in ReferencePath::segments()
  std::size_t index = 0;         // projection edge
  double s = 0;                  // arc length of the projection
  double x_n = 0, x_t = 0;       // robot in 𝒮
  double theta_e = 0;            // θ_t − θ_travel
  double phi_c = 0;              // eq. 3
  double d_g = 0;                // arc length to the current segment's end (eq. 4)
  double d_goal = 0;             // arc length to the path's end
  double cross_track = 0;        // m
  double nearest_pose_distance = 0;
  double curvature = 0;          // κ at the projection's pose
};

struct ControlOutput {
  Command command;
  ControlStatus status = ControlStatus::Following;
  ControlDiagnostics diagnostics;
};

class OrthogonalExponentialController {
 public:
  // Throws wiln::Error on invalid parameters.
  OrthogonalExponentialController(ReferencePath path, ControllerConfig config = {});

  // One control step from the localized pose x_2D. Throws wiln::Error on a non-finite pose.
  ControlOutput update(const Pose2D& robot);
  ControlOutput update(const Isometry3& robot) { return update(planar(robot)); }

  // Forgets the projection and unlatches a stop. `start_s`: the arc length to resume from (the next update
  // projects around it); otherwise the next update initializes globally (ReferencePath::project_global).
  void reset(std::optional<double> start_s = {});

  const ReferencePath& path() const { return path_; }
  const ControllerConfig& config() const { return c_; }
  ControlStatus status() const { return status_; }

 private:
  ControlOutput stop(ControlStatus s, const ControlDiagnostics& d);

  ReferencePath path_;
  ControllerConfig c_;
  std::optional<Projection> last_;
  std::optional<double> start_s_;
  bool turning_ = false;
  ControlStatus status_ = ControlStatus::Following;
  ControlDiagnostics last_diag_;
};

}  // namespace wiln::control

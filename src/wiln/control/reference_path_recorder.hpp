#pragma once
// Teach side of the reference path (report §3.4, ALGORITHMS.md §7): the robot poses 𝒢←ℛ estimated by ICP are
// subsampled to keep one every d_ref (3-D distance), tagged with the driving direction, and split into segments
// where the direction flips (forwards ↔ backwards) and at in-place turns, as the WILN ROS package does.
//
// Direction. The longitudinal motion s (the sum of each step's displacement along the previous pose's x axis) is
// tracked with hysteresis: the direction flips only once the robot has gone `direction_flip_distance` back from
// the farthest point reached in the current direction, in `direction_flip_poses` consecutive poses.
// Localization noise (a few cm per scan) never adds up to that, a single jump backwards (§6.1) is one pose,
// and the flip is placed where the robot really turned back (that farthest point), which starts the new
// segment. s is measured on the given (map) poses, which an IMU-only prior (no wheel odometry: the odometry
// frame does not translate) still moves. When the caller also gives the pose in the odometry frame — the prior's
// dead reckoning with fresh wheel velocity, which ICP's corrections never move — it vetoes what the map poses
// alone would decide: a direction change (or the first direction) needs the odometry to have gone at least half
// the flip distance the same way since the farthest point. A correction that moves the map poses back for good
// (an accepted ICP step along a corridor, §6.1; the teach records at the prior's 100 Hz, where "3 consecutive
// poses" is only 30 ms) is then taken as forward motion from the corrected place.
// Within a segment a pose is kept only when it lies ahead of the last kept one in the driving direction, so a
// short correction backwards below the flip distance leaves no zig-zag in the path.
//
// In-place turns. When a pose is kept and the yaw differs by more than `turn_yaw` from a kept pose of the
// segment within `turn_max_translation` of it (a turn of radius < turn_max_translation / turn_yaw, tighter than
// the OE controller follows: §5.4), the segment ends at the pose whose yaw differs most (the last one before
// the turn), the poses kept during the turn are dropped, and the new pose starts a new segment.
#include <cstddef>
#include <vector>

#include "wiln/core/config.hpp"
#include "wiln/core/reference_path.hpp"

namespace wiln::control {

struct RecorderConfig {
  double d_ref = 0.05;                  // m, Table 1 "reference trajectory pose distance"
  double direction_flip_distance = 0.25;  // m of opposite motion before the direction flips ...
  int direction_flip_poses = 3;           // ... in this many consecutive poses (a single ICP jump is not enough)
  double turn_yaw = 0.5;                // rad, yaw change that makes an in-place turn (ROS package: 0.5)
  double turn_max_translation = 0.3;    // m, "little translation" for that yaw change
  // Moving average of positions over 2w+1 kept poses of a segment (window shrunk at segment ends, which stay
  // fixed), applied by finish(). 0 (default) keeps the ICP poses as taught, as the report does (Table 1 has no
  // smoothing). It reduces position noise by ~√(2w+1) at the cost of cutting corners by ≈ w(w+1)·d_ref²/(6R)
  // (1 mm for w = 5 on R = 5 m); use it with the curvature speed term, which the report turned off because of
  // teach noise (§3.5, §6.3). Smoothing moves poses, so spacing is ≥ d_ref only without it.
  int smoothing_half_window = 0;
};

// Reads the recorder's keys from `section` without finishing it (so that a caller owning the same section
// can read its own keys and then call finish()).
void read_recorder_keys(config::Section& section, RecorderConfig& config);
// Reads the `teach` section's recorder keys and rejects any other key.
RecorderConfig read_recorder_config(config::Section section);

class ReferencePathRecorder {
 public:
  explicit ReferencePathRecorder(RecorderConfig config = {});  // throws wiln::Error on invalid values

  // One localization result: time t (s, strictly increasing) and the robot pose 𝒢←ℛ. Throws wiln::Error on a
  // non-finite time or pose, a time not after the previous one, or a rotation that is not one.
  void add(double t, const Isometry3& pose);
  // The same, with the robot pose in the odometry frame at t (null when the odometry is not informative then:
  // no fresh wheel velocity): it vetoes direction changes the odometry does not show.
  void add(double t, const Isometry3& pose, const Isometry3* odometry);

  // The kept poses decided so far (the last few may still be pending a direction decision).
  const ReferenceTrajectory& committed() const { return out_; }
  std::size_t received() const { return received_; }

  // Decides the pending poses (in the current direction), applies smoothing and returns x_ref. Throws
  // wiln::Error when fewer than two poses were kept (no pose at all, or the robot never moved d_ref).
  // The recorder is empty afterwards.
  ReferenceTrajectory finish();

 private:
  struct Raw {
    double t = 0;
    Isometry3 pose = Isometry3::Identity();
    double s = 0;  // longitudinal travel of the map poses
    double so = 0;  // ... of the odometry poses, within one unbroken run of them (odometry_run)
    std::int64_t odometry_run = -1;  // −1: no odometry pose
  };
  // Whether the odometry contradicts a move of `sign` (±1) from `from` to `to`: both have odometry poses of one
  // run, and it went less than half the flip distance that way.
  bool vetoed(const Raw& from, const Raw& to, int sign) const;
  void decide();
  void start_segment(const Raw& r, bool next_id);
  void keep(const Raw& r);

  RecorderConfig c_;
  ReferenceTrajectory out_;
  std::size_t segment_begin_ = 0;  // index in out_ of the current segment's first pose
  std::int32_t segment_ = 0;
  int direction_ = 0;              // 0 until the first sustained motion decides it
  bool have_prev_ = false;
  Raw prev_, extreme_;
  Isometry3 prev_odometry_ = Isometry3::Identity();  // at prev_, when it had one
  std::int64_t odometry_runs_ = 0;
  std::vector<Raw> pending_;
  std::size_t received_ = 0;
};

}  // namespace wiln::control

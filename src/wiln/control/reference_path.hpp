#pragma once
// The repeat-side reference path x_ref (report §3.4–3.5, ALGORITHMS.md §7–8): the taught poses projected to the
// plane, their arc length, driving segments, path heading and curvature, and the orthogonal projection of the
// robot on the path that defines the Frenet-Serret frame 𝒮 of the OE controller (Fig. 5).
//
// Heading convention: each pose carries the robot yaw θ_r it was taught with and the path heading θ_t — the
// direction of travel along the path — which is θ_r for a segment driven forwards and θ_r + π for one driven
// backwards. 𝒮 has its x_t axis along θ_t and its x_n axis to the left of it, so x_n > 0 means "left of the
// path" whichever way the robot faces.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "wiln/control/planar.hpp"
#include "wiln/core/reference_path.hpp"

namespace wiln::control {

// Where the path heading θ_t comes from.
enum class HeadingSource : std::uint8_t {
  Pose,       // the taught orientation (default): ICP's yaw is far less noisy than the direction between two
              // positions 5 cm apart (2 cm of position noise is ~0.4 rad of chord direction)
  Positions,  // the chord over ±curvature_neighbours/2 poses: for paths whose orientation means nothing
              // (drawn, GNSS tracks)
};

struct PathOptions {
  HeadingSource heading = HeadingSource::Pose;
  // κ of each pose from its ~10 nearest poses along the path (report §5.4): least-squares slope of θ_t against
  // arc length. Neighbours are taken along the path, not in space, so the two legs of an out-and-back road
  // (path C) do not mix.
  int curvature_neighbours = 10;
};

struct PathPose {
  double t = 0;            // s, teach clock
  double x = 0, y = 0;     // m, map frame
  double z = 0;            // m (kept for plots; not used by the controller)
  double yaw = 0;          // θ_r, robot yaw as taught
  double heading = 0;      // θ_t, direction of travel
  double s = 0;            // arc length from the path start (planar, across segments)
  double curvature = 0;    // κ, 1/m, > 0 turning left
  std::int32_t direction = 1;
  std::int32_t segment = 0;  // the trajectory's segment id
};

struct PathSegment {
  std::size_t begin = 0, end = 0;  // pose indices [begin, end)
  std::int32_t direction = 1;      // +1 forwards, −1 backwards
  std::int32_t id = 0;             // ReferencePose::segment
  double s_begin = 0, s_end = 0;
  std::size_t size() const { return end - begin; }
};

// The robot projected on the path. Edge `index` joins poses index and index+1 (for a one-pose segment both are
// the same pose).
struct Projection {
  std::size_t segment = 0;  // index into ReferencePath::segments()
  std::size_t index = 0;    // first pose of the edge
  double u = 0;             // position along the edge, [0, 1]
  Eigen::Vector2d point = Eigen::Vector2d::Zero();  // origin of 𝒮
  double s = 0;             // arc length at the projection
  double heading = 0;       // θ_t at the projection
  double x_t = 0, x_n = 0;  // robot origin in 𝒮 (x_t ≈ 0 except past a segment's ends)
  double cross_track = 0;   // |robot − projection| (Mondoloni et al. 2005; report §5.1)
  double nearest_pose_distance = 0;  // to the closest reference pose among those searched (τ_w, §3.5)
  std::size_t nearest_pose = 0;
};

class ReferencePath {
 public:
  // Throws wiln::Error for an empty or single-pose trajectory, non-finite values, a direction other than ±1,
  // segment ids that decrease or a segment whose direction changes, a path of zero length, or a segment whose
  // poses move against their direction tag (θ_t opposite to the motion: a wrong ±1 or a wrong robot frame).
  explicit ReferencePath(ReferenceTrajectory trajectory, PathOptions options = {});

  const std::vector<PathPose>& poses() const { return poses_; }
  const std::vector<PathSegment>& segments() const { return segments_; }
  const ReferenceTrajectory& trajectory() const { return trajectory_; }
  const PathOptions& options() const { return options_; }
  std::size_t size() const { return poses_.size(); }
  double length() const { return poses_.back().s; }

  // The path followed from its end (ALGORITHMS.md §7: repeat from the end). Poses in reverse order, segments
  // renumbered in the new driving order, each robot orientation turned by π about its own z axis (yaw + π, the
  // same slope), driving directions kept: a route taught forwards is driven forwards back along itself, and a
  // segment taught backwards is still driven backwards. Times become t_last − t (increasing again).
  ReferencePath reversed() const;

  // Initialization (no previous projection). Every pass of the path near the robot is a local minimum of the
  // distance along the path; among the passes along which the robot faces (direction of travel within 90°, or
  // a segment's first edge, where the robot may turn in place; all passes when none is within 1 m of the
  // nearest) and within `slack` metres of the closest of them, the earliest (smallest arc
  // length), so that a closed loop or a round trip starting where it ends is joined at its start, not at its
  // goal, and a robot on a round trip's return leg is joined there.
  Projection project_global(const Pose2D& robot, double slack) const;
  // Tracking: the closest edge of the previous projection's segment whose arc length overlaps
  // [previous.s − backward, previous.s + forward] and whose direction of travel is within 90° of the robot's
  // (when such an edge lies within 1 m of the nearest one). The bounded window keeps the projection on the current leg of an
  // out-and-back path and stops it jumping past a loop's start; it moves at most `forward` per call. The
  // heading gate keeps it off the other leg where the window holds both (around a U-turn).
  // `gate_heading` false: positions only (the controller's choice while the robot turns in place, when its
  // heading says nothing about which pass it is on).
  Projection project_local(const Pose2D& robot, const Projection& previous, double forward, double backward,
                           bool gate_heading = true) const;
  // A projection to track from, at pose `pose` (clamped to the path) of segment `segment` (clamped into it; a
  // segment past the end: the one holding the pose), with that pose's arc length: where a resume at a given
  // arc length, or an operator who put the robot on a taught pose, starts the tracking from (a global
  // projection could take a round trip's other pass).
  Projection anchor(std::size_t pose, std::size_t segment = static_cast<std::size_t>(-1)) const;
  // Into segment `segment`, over its edges with arc length ≤ its start + forward (joining the next segment).
  Projection project_segment_start(const Pose2D& robot, std::size_t segment, double forward) const;

  // d_g: arc length still to drive to the end of the path, and to the end of the projection's segment.
  double remaining(const Projection& p) const { return length() - p.s; }
  double remaining_in_segment(const Projection& p) const { return segments_[p.segment].s_end - p.s; }
  // Mean |κ| of the poses of p's segment with arc length in [p.s, p.s + distance] (the optional speed term).
  double mean_abs_curvature_ahead(const Projection& p, double distance) const;
  // θ_t interpolated on edge `index` at fraction u.
  double heading_at(std::size_t index, double u) const;

 private:
  // The robot's direction of travel (yaw, + π on a backward segment: as θ_e compares them) within 90° of θ_t
  // on edge `index` of `segment` at fraction u: the heading gate's test.
  bool faces_along(const Pose2D& robot, std::size_t segment, std::size_t index, double u) const;
  Projection project_edges(const Pose2D& robot, std::size_t segment, std::size_t first, std::size_t last,
                           double prefer_s, bool gate_heading = false) const;
  void compute_curvature();

  ReferenceTrajectory trajectory_;
  PathOptions options_;
  std::vector<PathPose> poses_;
  std::vector<PathSegment> segments_;
};

}  // namespace wiln::control

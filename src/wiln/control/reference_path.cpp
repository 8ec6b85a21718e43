#include "wiln/control/reference_path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "wiln/core/error.hpp"

namespace wiln::control {

namespace {
constexpr double kPi = std::numbers::pi;

std::string at(std::size_t i) { return "reference path: pose " + std::to_string(i) + ": "; }

bool finite_pose(const Isometry3& T) { return T.matrix().allFinite(); }

// How much farther than the nearest edge an edge the robot faces along may lie and still be preferred (m):
// the two legs of an out-and-back a metre apart plus localization noise. Beyond it the nearest edge is kept
// whatever its heading — e.g. while the robot turns in place at a segment start (an agreeing edge metres ahead
// must not pull the projection away from it); τ_w (1 m) stops the robot long before that matters.
constexpr double kHeadingGateReach = 1.0;

// Closest point of edge a→b to r: fraction u ∈ [0, 1] (0 for a zero-length edge: duplicate poses).
double edge_fraction(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& r) {
  const Eigen::Vector2d d = b - a;
  const double l2 = d.squaredNorm();
  if (!(l2 > 1e-18)) return 0.0;
  return std::clamp((r - a).dot(d) / l2, 0.0, 1.0);
}
}  // namespace

ReferencePath::ReferencePath(ReferenceTrajectory trajectory, PathOptions options)
    : trajectory_(std::move(trajectory)), options_(options) {
  if (trajectory_.empty()) throw Error("reference path: the trajectory is empty");
  if (trajectory_.size() < 2)
    throw Error("reference path: a single pose is not a path (the teach moved less than d_ref?)");
  if (options_.curvature_neighbours < 2 || options_.curvature_neighbours > 1000)
    throw Error("reference path: curvature_neighbours must be in [2, 1000]");
  poses_.reserve(trajectory_.size());
  for (std::size_t i = 0; i < trajectory_.size(); ++i) {
    const ReferencePose& r = trajectory_[i];
    if (!finite_pose(r.pose) || !std::isfinite(r.t)) throw Error(at(i) + "non-finite time or pose");
    if (r.direction != 1 && r.direction != -1)
      throw Error(at(i) + "direction is " + std::to_string(r.direction) + " (must be +1 or -1)");
    if (i > 0 && r.segment < trajectory_[i - 1].segment)
      throw Error(at(i) + "segment id " + std::to_string(r.segment) + " follows " +
                  std::to_string(trajectory_[i - 1].segment) + " (segment ids must not decrease)");
    if (i > 0 && r.segment == trajectory_[i - 1].segment && r.direction != trajectory_[i - 1].direction)
      throw Error(at(i) + "the driving direction changes inside segment " + std::to_string(r.segment));
    PathPose p;
    p.t = r.t;
    p.x = r.pose.translation().x();
    p.y = r.pose.translation().y();
    p.z = r.pose.translation().z();
    p.yaw = yaw_of(r.pose.linear());
    p.heading = wrap_angle(p.yaw + (r.direction < 0 ? kPi : 0.0));
    p.direction = r.direction;
    p.segment = r.segment;
    if (i > 0) p.s = poses_.back().s + std::hypot(p.x - poses_.back().x, p.y - poses_.back().y);
    poses_.push_back(p);
    if (i == 0 || r.segment != trajectory_[i - 1].segment)
      segments_.push_back({i, i + 1, r.direction, r.segment, p.s, p.s});
    segments_.back().end = i + 1;
    segments_.back().s_end = p.s;
  }
  if (!(length() > 1e-9)) throw Error("reference path: every pose is at the same place (zero length)");

  if (options_.heading == HeadingSource::Positions) {
    const std::size_t h = static_cast<std::size_t>(std::max(1, options_.curvature_neighbours / 2));
    for (const PathSegment& g : segments_)
      for (std::size_t i = g.begin; i < g.end; ++i) {
        const std::size_t a = i >= g.begin + h ? i - h : g.begin, b = std::min(i + h, g.end - 1);
        const double dx = poses_[b].x - poses_[a].x, dy = poses_[b].y - poses_[a].y;
        // A segment without extent (one pose, all duplicates) keeps the taught heading.
        if (std::hypot(dx, dy) > 1e-9) poses_[i].heading = std::atan2(dy, dx);
      }
  }

  // The direction tags must agree with the motion: the taught path advances along θ_t on (length-weighted)
  // average. Otherwise the follower would steer the robot against the path.
  for (const PathSegment& g : segments_) {
    double along = 0, total = 0;
    for (std::size_t i = g.begin; i + 1 < g.end; ++i) {
      const double dx = poses_[i + 1].x - poses_[i].x, dy = poses_[i + 1].y - poses_[i].y;
      const double l = std::hypot(dx, dy);
      const double h = heading_at(i, 0.5);
      along += dx * std::cos(h) + dy * std::sin(h);
      total += l;
    }
    if (total > 0.2 && along < 0)
      throw Error("reference path: segment " + std::to_string(g.id) + " (poses " + std::to_string(g.begin) + "–" +
                  std::to_string(g.end - 1) + ") moves against its heading: its direction (" +
                  std::to_string(g.direction) + ") or the robot frame's x axis is wrong");
  }
  compute_curvature();
}

void ReferencePath::compute_curvature() {
  const std::size_t want = static_cast<std::size_t>(options_.curvature_neighbours) + 1;  // the pose and its ~10
  for (const PathSegment& g : segments_) {
    const std::size_t n = g.size();
    for (std::size_t i = g.begin; i < g.end; ++i) {
      // A window of `want` consecutive poses centred on i, shifted inside the segment near its ends.
      const std::size_t w = std::min(want, n);
      std::size_t a = i >= g.begin + w / 2 ? i - w / 2 : g.begin;
      if (a + w > g.end) a = g.end - w;
      // Abscissa: the position along pose i's tangent, not the cumulative arc length, which position noise
      // lengthens (by σ²/d_ref², 4 % at σ = 1 cm) and so shrinks κ.
      const double c = std::cos(poses_[i].heading), sn = std::sin(poses_[i].heading);
      auto along = [&](std::size_t j) { return (poses_[j].x - poses_[i].x) * c + (poses_[j].y - poses_[i].y) * sn; };
      auto turn = [&](std::size_t j) { return wrap_angle(poses_[j].heading - poses_[i].heading); };  // unwrapped at i
      double ms = 0, mh = 0;
      for (std::size_t j = a; j < a + w; ++j) {
        ms += along(j);
        mh += turn(j);
      }
      ms /= static_cast<double>(w);
      mh /= static_cast<double>(w);
      double sxx = 0, sxy = 0;
      for (std::size_t j = a; j < a + w; ++j) {
        const double ds = along(j) - ms;
        sxx += ds * ds;
        sxy += ds * (turn(j) - mh);
      }
      // Least-squares slope dθ_t/ds. Coincident poses (an in-place turn, duplicates) have no extent: κ left at 0.
      poses_[i].curvature = sxx > 1e-12 ? sxy / sxx : 0.0;
    }
  }
}

double ReferencePath::heading_at(std::size_t index, double u) const {
  const std::size_t j = std::min(index + 1, poses_.size() - 1);
  if (poses_[j].segment != poses_[index].segment) return poses_[index].heading;
  return wrap_angle(poses_[index].heading + u * wrap_angle(poses_[j].heading - poses_[index].heading));
}

ReferencePath ReferencePath::reversed() const { return ReferencePath(wiln::reversed(trajectory_), options_); }

bool ReferencePath::faces_along(const Pose2D& robot, std::size_t segment, std::size_t index, double u) const {
  const double travel = robot.yaw + (segments_[segment].direction < 0 ? std::numbers::pi : 0.0);
  return std::abs(wrap_angle(heading_at(index, u) - travel)) <= std::numbers::pi / 2;
}

Projection ReferencePath::project_edges(const Pose2D& robot, std::size_t segment, std::size_t first,
                                        std::size_t last, double prefer_s, bool gate_heading) const {
  const PathSegment& g = segments_[segment];
  const Eigen::Vector2d r(robot.x, robot.y);
  auto pos = [&](std::size_t i) { return Eigen::Vector2d(poses_[i].x, poses_[i].y); };
  // Edges are [i, i+1] for i in [g.begin, g.end − 2]; a one-pose segment has the single degenerate edge [b, b].
  const std::size_t last_edge = g.size() >= 2 ? g.end - 2 : g.begin;
  first = std::clamp(first, g.begin, last_edge);
  last = std::clamp(last, first, last_edge);

  // Heading gate (gate_heading): edges whose direction of travel differs from the robot's by more than 90° are
  // another pass of the path (the other leg of an out-and-back, across a U-turn), not the robot's own, and are
  // left out when an edge that agrees lies within kHeadingGateReach of the nearest. The controller compares the
  // same two angles (θ_e).
  auto agrees = [&](std::size_t i, double u) { return faces_along(robot, segment, i, u); };
  double best_d = std::numeric_limits<double>::infinity(), best_agreeing = best_d;
  for (std::size_t i = first; i <= last; ++i) {
    const std::size_t j = g.size() >= 2 ? i + 1 : i;
    const double u = edge_fraction(pos(i), pos(j), r);
    const double d = (r - (pos(i) + u * (pos(j) - pos(i)))).norm();
    best_d = std::min(best_d, d);
    if (gate_heading && agrees(i, u)) best_agreeing = std::min(best_agreeing, d);
  }
  const bool gated = gate_heading && best_agreeing <= best_d + kHeadingGateReach;
  if (gated) best_d = best_agreeing;
  Projection p;
  p.segment = segment;
  double best_key = std::numeric_limits<double>::infinity();
  double nearest = std::numeric_limits<double>::infinity();
  const double tie = 1e-9;
  for (std::size_t i = first; i <= last; ++i) {
    const std::size_t j = g.size() >= 2 ? i + 1 : i;
    const Eigen::Vector2d a = pos(i), b = pos(j);
    if (const double dv = (r - a).norm(); dv < nearest) {
      nearest = dv;
      p.nearest_pose = i;
    }
    if (const double dv = (r - b).norm(); dv < nearest) {
      nearest = dv;
      p.nearest_pose = j;
    }
    const double u = edge_fraction(a, b, r);
    const Eigen::Vector2d q = a + u * (b - a);
    const double d = (r - q).norm();
    if (d > best_d + tie) continue;
    if (gated && !agrees(i, u)) continue;
    const double s = poses_[i].s + u * (poses_[j].s - poses_[i].s);
    // Ties (duplicate poses, a point equidistant from two edges): the one nearest the previous projection.
    const double key = std::abs(s - prefer_s);
    if (key < best_key) {
      best_key = key;
      p.index = i;
      p.u = u;
      p.point = q;
      p.s = s;
      p.cross_track = d;
    }
  }
  p.nearest_pose_distance = nearest;
  p.heading = heading_at(p.index, p.u);
  const Eigen::Vector2d rel = r - p.point;
  p.x_t = rel.x() * std::cos(p.heading) + rel.y() * std::sin(p.heading);
  p.x_n = -rel.x() * std::sin(p.heading) + rel.y() * std::cos(p.heading);
  return p;
}

Projection ReferencePath::project_global(const Pose2D& robot, double slack) const {
  // Each pass of the path near the robot is a local minimum of the edge distance along the path. Take the
  // closest such minimum's distance, then the earliest minimum (segment order, then arc length) within `slack`.
  const Eigen::Vector2d r(robot.x, robot.y);
  struct Candidate {
    std::size_t segment, edge;
    double d;
    bool agrees;  // direction of travel within 90° of the robot's (the heading gate of project_edges)
  };
  std::vector<Candidate> minima;
  std::vector<double> d;
  for (std::size_t k = 0; k < segments_.size(); ++k) {
    const PathSegment& g = segments_[k];
    const std::size_t edges = g.size() >= 2 ? g.size() - 1 : 1;
    d.assign(edges, 0.0);
    for (std::size_t e = 0; e < edges; ++e) {
      const std::size_t i = g.begin + e, j = g.size() >= 2 ? i + 1 : i;
      const Eigen::Vector2d a(poses_[i].x, poses_[i].y), b(poses_[j].x, poses_[j].y);
      d[e] = (r - (a + edge_fraction(a, b, r) * (b - a))).norm();
    }
    for (std::size_t e = 0; e < edges; ++e) {
      if (!((e == 0 || d[e] <= d[e - 1]) && (e + 1 == edges || d[e] <= d[e + 1]))) continue;
      const std::size_t i = g.begin + e, j = g.size() >= 2 ? i + 1 : i;
      const double u = edge_fraction({poses_[i].x, poses_[i].y}, {poses_[j].x, poses_[j].y}, r);
      // A segment's first edge agrees whatever the heading: the controller turns the robot in place there. (A
      // round trip that ends where it starts, with the robot facing back: the start, not the goal, which the
      // heading alone would pick, ending the repeat before it began.)
      const bool agrees = e == 0 || faces_along(robot, k, i, u);
      minima.push_back({k, i, d[e], agrees});
    }
  }
  // Passes the robot faces along first (a round trip's start and goal coincide; so do its legs), when one lies
  // within kHeadingGateReach of the nearest pass.
  double best = std::numeric_limits<double>::infinity(), best_agreeing = best;
  for (const Candidate& c : minima) {
    best = std::min(best, c.d);
    if (c.agrees) best_agreeing = std::min(best_agreeing, c.d);
  }
  const bool gated = best_agreeing <= best + kHeadingGateReach;
  if (gated) best = best_agreeing;
  for (const Candidate& c : minima)
    if ((c.agrees || !gated) && c.d <= best + slack) return project_edges(robot, c.segment, c.edge, c.edge, 0.0);
  return project_edges(robot, 0, segments_[0].begin, segments_[0].end, 0.0);  // unreachable
}

Projection ReferencePath::project_local(const Pose2D& robot, const Projection& previous, double forward,
                                        double backward, bool gate_heading) const {
  const PathSegment& g = segments_[std::min(previous.segment, segments_.size() - 1)];
  const std::size_t seg = std::min(previous.segment, segments_.size() - 1);
  std::size_t first = std::clamp(previous.index, g.begin, g.end - 1), last = first;
  while (first > g.begin && poses_[first].s > previous.s - backward) --first;
  while (last + 2 < g.end && poses_[last + 1].s < previous.s + forward) ++last;
  return project_edges(robot, seg, first, last, previous.s, gate_heading);
}

Projection ReferencePath::anchor(std::size_t pose, std::size_t segment) const {
  pose = std::min(pose, poses_.size() - 1);
  if (segment >= segments_.size()) {  // the segment that holds the pose
    segment = 0;
    while (segment + 1 < segments_.size() && pose >= segments_[segment].end) ++segment;
  }
  const PathSegment& g = segments_[segment];
  Projection a;
  a.segment = segment;
  a.index = std::clamp(pose, g.begin, g.end - 1);
  a.s = poses_[a.index].s;
  return a;
}

Projection ReferencePath::project_segment_start(const Pose2D& robot, std::size_t segment, double forward) const {
  const PathSegment& g = segments_.at(segment);
  std::size_t last = g.begin;
  while (last + 2 < g.end && poses_[last + 1].s < g.s_begin + forward) ++last;
  return project_edges(robot, segment, g.begin, last, g.s_begin);
}

double ReferencePath::mean_abs_curvature_ahead(const Projection& p, double distance) const {
  const PathSegment& g = segments_[p.segment];
  double sum = 0;
  int n = 0;
  for (std::size_t i = p.index; i < g.end && poses_[i].s <= p.s + distance; ++i) {
    sum += std::abs(poses_[i].curvature);
    ++n;
  }
  return n ? sum / n : 0.0;
}

}  // namespace wiln::control

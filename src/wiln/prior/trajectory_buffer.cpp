#include "wiln/prior/trajectory_buffer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "wiln/core/error.hpp"

namespace wiln::prior {

namespace {
std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}
}  // namespace

Isometry3 StampedPose::isometry() const {
  Isometry3 T = Isometry3::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = p;
  return T;
}

StampedPose interpolate(const StampedPose& a, const StampedPose& b, double f) {
  // Geodesic on SO(3): q = qa · Exp(f · Log(qa⁻¹ qb)), taking the short way (qb and −qb are one rotation,
  // which is what keeps a yaw from +179° to −179° going through ±180° and not through 0).
  Eigen::Quaterniond d = a.q.conjugate() * b.q;
  if (d.w() < 0) d.coeffs() = -d.coeffs();
  const Eigen::Vector3d v = d.vec();
  const double s = v.norm();
  StampedPose out;
  out.t = a.t + f * (b.t - a.t);
  if (s < 1e-12) {
    out.q = a.q;
  } else {
    const double angle = 2.0 * std::atan2(s, d.w());
    out.q = (a.q * Eigen::Quaterniond(Eigen::AngleAxisd(f * angle, v / s))).normalized();
  }
  out.p = a.p + f * (b.p - a.p);
  return out;
}

void TrajectoryBuffer::push(double t, const Isometry3& T) {
  StampedPose s;
  s.t = t;
  s.q = Eigen::Quaterniond(T.linear()).normalized();
  s.p = T.translation();
  push(s);
}

void TrajectoryBuffer::push(const StampedPose& s) {
  if (!std::isfinite(s.t) || !s.p.allFinite() || !s.q.coeffs().allFinite())
    throw Error("trajectory: non-finite pose" + (std::isfinite(s.t) ? fmt(" at t=%.6f s", s.t) : std::string()));
  if (!poses_.empty() && !(s.t > poses_.back().t))
    throw Error(fmt("trajectory: pose at t=%.6f s is not after the newest one (t=%.6f s)", s.t, poses_.back().t));
  poses_.push_back(s);
  if (opt_.max_duration > 0)
    while (poses_.size() > 2 && poses_.front().t < s.t - opt_.max_duration) poses_.pop_front();
}

double TrajectoryBuffer::start_time() const {
  if (poses_.empty()) throw Error("trajectory: empty (no prior pose yet)");
  return poses_.front().t;
}

double TrajectoryBuffer::end_time() const {
  if (poses_.empty()) throw Error("trajectory: empty (no prior pose yet)");
  return poses_.back().t;
}

std::string TrajectoryBuffer::why_not(double t) const {
  if (!std::isfinite(t)) return "trajectory: query at a non-finite time";
  if (poses_.empty()) return fmt("trajectory: no prior pose yet (query at t=%.6f s)", t);
  const double t0 = poses_.front().t, t1 = poses_.back().t;
  if (t < t0)
    return fmt("trajectory: t=%.6f s is before the prior's start (%.6f s, %.3f s earlier); no pose there", t, t0, t0 - t);
  if (t > t1) {
    const double past = t - t1;
    if (opt_.extrapolation == Extrapolation::None)
      return fmt("trajectory: t=%.6f s is past the prior's end (%.6f s) and extrapolation is disabled", t, t1);
    if (past > opt_.max_extrapolation)
      return fmt("trajectory: t=%.6f s is %.3f s past the prior's end, more than the extrapolation limit (%.3f s)", t,
                 past, opt_.max_extrapolation);
    return {};
  }
  const auto it = std::lower_bound(poses_.begin(), poses_.end(), t, [](const StampedPose& p, double x) { return p.t < x; });
  if (it != poses_.begin() && it->t != t) {
    const double gap = it->t - std::prev(it)->t;
    if (gap > opt_.max_gap)
      return fmt("trajectory: t=%.6f s falls in a %.3f s gap of the prior (no IMU sample from %.6f s)", t, gap,
                 std::prev(it)->t);
  }
  return {};
}

bool TrajectoryBuffer::covers(double t) const { return why_not(t).empty(); }

StampedPose TrajectoryBuffer::pose_at(double t) const {
  if (const std::string why = why_not(t); !why.empty()) throw Error(why);
  const double t1 = poses_.back().t;
  if (t >= t1) {
    if (t == t1 || opt_.extrapolation == Extrapolation::Hold || poses_.size() < 2) {
      StampedPose p = poses_.back();
      p.t = t;
      return p;
    }
    const StampedPose& a = poses_[poses_.size() - 2];
    const StampedPose& b = poses_.back();
    return interpolate(a, b, (t - a.t) / (b.t - a.t));  // f > 1: the last step's twist continued
  }
  const auto it = std::upper_bound(poses_.begin(), poses_.end(), t, [](double x, const StampedPose& p) { return x < p.t; });
  const StampedPose& b = *it;
  const StampedPose& a = *std::prev(it);
  if (t == a.t) return a;  // exact at samples, not merely close
  return interpolate(a, b, (t - a.t) / (b.t - a.t));
}

Isometry3 TrajectoryBuffer::at(double t) const { return pose_at(t).isometry(); }

Isometry3 TrajectoryBuffer::relative(double t_from, double t_to) const { return at(t_from).inverse() * at(t_to); }

}  // namespace wiln::prior

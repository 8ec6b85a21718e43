#include "wiln/sim/trajectory.hpp"

#include <algorithm>

#include "wiln/core/error.hpp"

namespace wiln::sim {

Isometry3 interpolate(const Isometry3& a, const Isometry3& b, double f) {
  Isometry3 out = Isometry3::Identity();
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  out.linear() = qa.slerp(f, qb).toRotationMatrix();
  out.translation() = (1 - f) * a.translation() + f * b.translation();
  return out;
}

void PoseBuffer::push(double t, const Isometry3& pose) {
  if (!buf_.empty() && t <= buf_.back().t) throw Error("sim: pose times must increase");
  buf_.push_back({t, pose});
  while (buf_.size() > 2 && buf_.front().t < t - keep_) buf_.pop_front();
}

Isometry3 PoseBuffer::at(double t) const {
  if (buf_.empty()) throw Error("sim: no pose recorded yet");
  if (t <= buf_.front().t) return buf_.front().pose;
  if (t >= buf_.back().t) return buf_.back().pose;
  auto it = std::lower_bound(buf_.begin(), buf_.end(), t, [](const StampedPose& p, double v) { return p.t < v; });
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  return interpolate(a.pose, b.pose, (t - a.t) / (b.t - a.t));
}

}  // namespace wiln::sim

#pragma once
// Ground truth at any time of a run: the simulator's physics steps (10 ms apart) or a recorded ground-truth
// stream, interpolated linearly in translation and by slerp in rotation. Internal to closed_loop.
#include <algorithm>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "wiln/core/error.hpp"
#include "wiln/core/transform.hpp"

namespace wiln::closed_loop {

class TruthBuffer {
 public:
  // Poses must come in increasing time; a sample not after the newest is ignored (recordings repeat stamps).
  void add(double t, const Isometry3& world_robot) {
    if (!poses_.empty() && !(t > poses_.back().first)) return;
    poses_.emplace_back(t, world_robot);
  }
  template <class Samples>  // anything with .t and .pose (sim::GroundTruth, io::StampedTransform)
  void add_all(const Samples& samples) {
    for (const auto& s : samples) add(s.t, s.pose);
  }
  bool empty() const { return poses_.empty(); }
  double newest() const { return poses_.empty() ? 0.0 : poses_.back().first; }
  // The truth at t when the stream covers it: within kEdge of its first / last sample, and between two samples
  // at most kMaxGap apart (a recorded stream that stops, or drops out, gives no truth rather than a frozen one).
  static constexpr double kEdge = 0.1, kMaxGap = 1.0;  // s
  std::optional<Isometry3> covered(double t) const {
    if (poses_.empty() || !(t >= poses_.front().first - kEdge) || !(t <= poses_.back().first + kEdge)) return std::nullopt;
    auto it = std::lower_bound(poses_.begin(), poses_.end(), t, [](const auto& p, double v) { return p.first < v; });
    if (it != poses_.begin() && it != poses_.end() && it->first - (it - 1)->first > kMaxGap) return std::nullopt;
    return at(t);
  }
  // Clamped to the first / last pose outside the covered interval (the simulator's truth covers every step).
  Isometry3 at(double t) const {
    if (poses_.empty()) throw Error("ground truth: no pose yet");
    auto it = std::lower_bound(poses_.begin(), poses_.end(), t, [](const auto& p, double v) { return p.first < v; });
    if (it == poses_.begin()) return it->second;
    if (it == poses_.end()) return poses_.back().second;
    const auto& [t1, T1] = *it;
    const auto& [t0, T0] = *(it - 1);
    const double a = t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
    Isometry3 T = Isometry3::Identity();
    T.translation() = (1 - a) * T0.translation() + a * T1.translation();
    T.linear() = Eigen::Quaterniond(T0.rotation()).slerp(a, Eigen::Quaterniond(T1.rotation())).toRotationMatrix();
    return T;
  }

 private:
  std::vector<std::pair<double, Isometry3>> poses_;
};

}  // namespace wiln::closed_loop

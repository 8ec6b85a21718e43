#include "wiln/control/reference_path_recorder.hpp"

#include <cmath>
#include <string>

#include "wiln/control/planar.hpp"
#include "wiln/core/error.hpp"

namespace wiln::control {

void read_recorder_keys(config::Section& s, RecorderConfig& c) {
  c.d_ref = s.number("d_ref", c.d_ref, 1e-3, 10.0);
  c.direction_flip_distance = s.number("direction_flip_distance", c.direction_flip_distance, 1e-3, 100.0);
  c.direction_flip_poses = s.integer("direction_flip_poses", c.direction_flip_poses, 1, 1000);
  c.turn_yaw = s.number("turn_yaw", c.turn_yaw, 0.01, 3.14159);
  c.turn_max_translation = s.number("turn_max_translation", c.turn_max_translation, 0.0, 100.0);
  c.smoothing_half_window = s.integer("smoothing_half_window", c.smoothing_half_window, 0, 1000);
}

RecorderConfig read_recorder_config(config::Section s) {
  RecorderConfig c;
  read_recorder_keys(s, c);
  s.finish();
  return c;
}

ReferencePathRecorder::ReferencePathRecorder(RecorderConfig config) : c_(config) {
  if (!(c_.d_ref > 0) || !(c_.direction_flip_distance > 0) || c_.direction_flip_poses < 1 || !(c_.turn_yaw > 0) ||
      !(c_.turn_max_translation >= 0) || c_.smoothing_half_window < 0)
    throw Error("reference path recorder: d_ref, direction_flip_distance, direction_flip_poses and turn_yaw must be > 0, "
                "turn_max_translation and smoothing_half_window ≥ 0");
}

void ReferencePathRecorder::add(double t, const Isometry3& pose) { add(t, pose, nullptr); }

void ReferencePathRecorder::add(double t, const Isometry3& pose, const Isometry3* odometry) {
  auto fail = [&](const std::string& what) {
    throw Error("reference path recorder: pose at t = " + std::to_string(t) + ": " + what);
  };
  if (!std::isfinite(t) || !pose.matrix().allFinite()) fail("non-finite time or pose");
  if (odometry && !odometry->matrix().allFinite()) fail("non-finite odometry pose");
  const Eigen::Matrix3d R = pose.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    fail("the rotation is not orthonormal");
  if (have_prev_ && !(t > prev_.t)) fail("time is not after the previous pose's (" + std::to_string(prev_.t) + ")");
  ++received_;
  Raw r{t, pose, 0.0};
  // Longitudinal step in the previous robot frame: its sign is the driving direction.
  auto step = [](const Isometry3& a, const Isometry3& b) { return (a.linear().transpose() * (b.translation() - a.translation())).x(); };
  if (have_prev_) r.s = prev_.s + step(prev_.pose, pose);
  if (odometry) {
    const bool continues = have_prev_ && prev_.odometry_run >= 0;
    r.odometry_run = continues ? prev_.odometry_run : odometry_runs_++;
    r.so = continues ? prev_.so + step(prev_odometry_, *odometry) : 0.0;
    prev_odometry_ = *odometry;
  }
  if (!have_prev_) extreme_ = r;  // the start: direction still undecided
  prev_ = r;
  have_prev_ = true;
  pending_.push_back(r);
  decide();
}

bool ReferencePathRecorder::vetoed(const Raw& from, const Raw& to, int sign) const {
  if (from.odometry_run < 0 || from.odometry_run != to.odometry_run) return false;
  return sign * (to.so - from.so) < 0.5 * c_.direction_flip_distance;
}

// Decides pending poses: a pose at or beyond the farthest point in the current direction confirms the
// direction for every pose before it; a pose `direction_flip_distance` behind it flips the direction there.
void ReferencePathRecorder::decide() {
  std::size_t k = 0;
  int beyond = 0;  // consecutive pending poses at least the flip distance back
  // Pending poses 0 … k are motion in the current direction: keep them, pending_[k] is the farthest point.
  auto confirm_through = [&](std::size_t last) {
    for (std::size_t j = 0; j <= last; ++j) keep(pending_[j]);
    extreme_ = pending_[last];
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(last) + 1);
    k = 0;
    beyond = 0;
  };
  while (k < pending_.size()) {
    const Raw& r = pending_[k];
    if (direction_ == 0) {
      if (std::abs(r.s - extreme_.s) >= c_.direction_flip_distance) {
        const int d = r.s > extreme_.s ? 1 : -1;
        if (vetoed(extreme_, r, d)) {
          // The map poses moved, the robot did not (a correction at the start): start again from here.
          extreme_ = r;
          pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(k));
          k = 1;  // pending_[0] is r
          continue;
        }
        direction_ = d;
        start_segment(extreme_, false);
        k = 0;
        continue;
      }
      ++k;
      continue;
    }
    const double advance = direction_ * (r.s - extreme_.s);
    if (advance >= 0) {
      confirm_through(k);
      continue;
    }
    beyond = -advance >= c_.direction_flip_distance ? beyond + 1 : 0;
    // Sustained: several scans in a row, so that one localization jump backwards (§6.1) is not a reversal.
    if (beyond >= c_.direction_flip_poses && vetoed(extreme_, r, -direction_)) {
      // The map poses went back, the odometry did not: a correction. The robot goes on in its direction from
      // the corrected place (keep() records nothing until it passes the last kept pose again).
      confirm_through(k);
      continue;
    }
    if (beyond >= c_.direction_flip_poses) {
      direction_ = -direction_;
      start_segment(extreme_, true);  // the turning point ends one segment and starts the next
      k = 0;
      beyond = 0;
      continue;
    }
    ++k;
  }
}

void ReferencePathRecorder::start_segment(const Raw& r, bool next_id) {
  if (next_id && !out_.empty()) ++segment_;
  segment_begin_ = out_.size();
  out_.push_back({r.t, r.pose, segment_, direction_});
}

void ReferencePathRecorder::keep(const Raw& r) {
  // out_ is not empty here: the direction is decided, so start_segment() has run.
  const ReferencePose& last = out_.back();
  const Eigen::Vector3d d = r.pose.translation() - last.pose.translation();
  if (d.norm() < c_.d_ref) return;
  // Ahead in the driving direction, seen from the new pose (so that it also holds right after a turn).
  if (direction_ * (r.pose.linear().transpose() * d).x() <= 0) return;

  // In-place turn: a large yaw change over little translation within the segment.
  const double yaw = yaw_of(r.pose.linear());
  std::size_t turn_from = out_.size();
  double worst = 0;
  for (std::size_t i = out_.size(); i-- > segment_begin_;) {
    const bool last_kept = i + 1 == out_.size();
    if (!last_kept && (r.pose.translation() - out_[i].pose.translation()).norm() > c_.turn_max_translation) break;
    const double dy = std::abs(wrap_angle(yaw - yaw_of(out_[i].pose.linear())));
    if (dy > worst) {
      worst = dy;
      turn_from = i;
    }
  }
  if (worst > c_.turn_yaw) {
    if (turn_from == segment_begin_) {
      // The whole (short) segment is part of the turn: it restarts here instead of leaving a one-pose segment.
      out_.resize(segment_begin_);
      out_.push_back({r.t, r.pose, segment_, direction_});
    } else {
      out_.resize(turn_from + 1);  // drop the poses kept while turning
      ++segment_;
      segment_begin_ = out_.size();
      out_.push_back({r.t, r.pose, segment_, direction_});
    }
    return;
  }
  out_.push_back({r.t, r.pose, segment_, direction_});
}

ReferenceTrajectory ReferencePathRecorder::finish() {
  if (have_prev_) {
    if (direction_ == 0) {  // never moved the flip distance: forwards unless it went backwards
      direction_ = prev_.s < extreme_.s ? -1 : 1;
      start_segment(extreme_, false);
    }
    for (const Raw& r : pending_) keep(r);
    pending_.clear();
  }
  ReferenceTrajectory out = std::move(out_);
  const std::size_t received = received_;
  *this = ReferencePathRecorder(c_);
  // A teach that ends with a turn on the spot leaves a last segment of one pose (the one after the turn): it
  // has no direction of travel to follow, and a repeat could never pass it. The path ends before the turn.
  if (out.size() >= 3 && out.back().segment != out[out.size() - 2].segment) out.pop_back();
  if (out.size() < 2)
    throw Error("reference path recorder: " + std::to_string(out.size()) + " pose(s) kept from " +
                std::to_string(received) + " received: the robot did not move d_ref = " + std::to_string(c_.d_ref) +
                " m (no reference path)");
  if (const int w = c_.smoothing_half_window; w > 0) {
    const ReferenceTrajectory raw = out;
    std::size_t b = 0;
    while (b < raw.size()) {
      std::size_t e = b;
      while (e < raw.size() && raw[e].segment == raw[b].segment) ++e;
      for (std::size_t i = b; i < e; ++i) {
        const std::size_t h = std::min({static_cast<std::size_t>(w), i - b, e - 1 - i});
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (std::size_t j = i - h; j <= i + h; ++j) sum += raw[j].pose.translation();
        out[i].pose.translation() = sum / static_cast<double>(2 * h + 1);
      }
      b = e;
    }
  }
  return out;
}

}  // namespace wiln::control

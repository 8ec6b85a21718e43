#include "wiln/prior/prior_integrator.hpp"

#include "wiln/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <cstdio>
#include <string>

namespace wiln::prior {

PriorIntegrator::PriorIntegrator(IntegratorOptions options, Warnings* warnings)
    : opt_(options),
      own_warnings_(warnings ? nullptr : std::make_shared<Warnings>()),
      warnings_(warnings ? warnings : own_warnings_.get()),
      filter_(options.madgwick, warnings_),
      traj_(options.trajectory),
      q_imu_robot_(Eigen::Quaterniond(options.robot_to_imu.linear()).conjugate().normalized()),
      imu_gate_(options.max_time_jump),
      wheel_gate_(options.max_time_jump) {
  init_window_.reserve(static_cast<std::size_t>(std::max(1, opt_.madgwick.init_samples)));
}

namespace {
// After the gate dropped a held sample: what it was, once per stream (Warnings counts the rest).
void warn_jump(Warnings& w, const char* stream, JumpVerdict v, double held_t, double last_t) {
  if (v != JumpVerdict::DroppedGlitch) return;
  char buf[240];
  std::snprintf(buf, sizeof buf,
                "%s sample stamped %.6f s (%.3f s after the one before) dropped: the next sample did not continue "
                "from it (stamped before it, or jumping again), so its stamp was wrong (prior.max_time_jump)",
                stream, held_t, held_t - last_t);
  w.warn(std::string(stream) + "_time_glitch", buf);
}
}  // namespace

void PriorIntegrator::add_wheels(const WheelSample& w) { add_checked_velocity(skid_steer(w, opt_.odometry)); }

void PriorIntegrator::add_body_velocity(const BodyVelocity& in) {
  BodyVelocity v = in;
  v.linear *= opt_.odometry.scale;  // (skid_steer scales wheel speeds the same way)
  add_checked_velocity(v);
}

void PriorIntegrator::add_checked_velocity(const BodyVelocity& v) {
  if (!std::isfinite(v.t) || !v.linear.allFinite() || !std::isfinite(v.yaw_rate)) {
    warnings_->warn("wheel_non_finite", "wheel / body-velocity sample with a non-finite value rejected");
    return;
  }
  const std::optional<double> last = velocity_ ? std::optional<double>(velocity_->t) : std::nullopt;
  const auto held = wheel_gate_.held_time();
  const JumpVerdict verdict = wheel_gate_.push(v, last, [&](const BodyVelocity& x) { add_velocity(x); });
  if (held && last) warn_jump(*warnings_, "wheel", verdict, *held, *last);
}

void PriorIntegrator::add_velocity(const BodyVelocity& v) {
  if (velocity_ && !(v.t > velocity_->t)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "wheel sample at t=%.6f s rejected: not after the previous one (%.6f s)", v.t,
                  velocity_->t);
    warnings_->warn("wheel_out_of_order", buf);
    return;
  }
  // While the attitude initialises: do the wheels say the robot moves (then its gyro mean is no bias)?
  if (!filter_.initialized()) {
    init_speed_sum_ += v.linear.norm();
    init_yaw_rate_sum_ += v.yaw_rate;
    ++init_wheel_samples_;
  }
  if (velocity_ && v.t - velocity_->t <= opt_.wheel_timeout) {
    BodyVelocity a = v;
    a.linear = (v.linear - velocity_->linear) / (v.t - velocity_->t);
    acceleration_ = a;
  } else {
    acceleration_.reset();  // after a gap the difference is not an acceleration
  }
  velocity_ = v;
}

bool PriorIntegrator::wheels_moved() const {
  if (init_wheel_samples_ == 0) return false;
  const double n = init_wheel_samples_;
  return init_speed_sum_ / n > 0.05 || std::abs(init_yaw_rate_sum_ / n) > 0.02;  // m/s, rad/s
}

void PriorIntegrator::clear_init_window() {
  init_window_.clear();
  init_compensated_.clear();
  init_speed_sum_ = init_yaw_rate_sum_ = 0;
  init_wheel_samples_ = 0;
}

PriorIntegrator::Unseen PriorIntegrator::unseen_at(double t) const {
  if (unseen_history_.empty() || t >= unseen_history_.back().first) return unseen_;
  // The last step at or before t (the oldest kept for an earlier t).
  auto it = std::upper_bound(unseen_history_.begin(), unseen_history_.end(), t,
                             [](double x, const auto& e) { return x < e.first; });
  if (it == unseen_history_.begin()) return it->second;
  return std::prev(it)->second;
}

Eigen::Quaterniond PriorIntegrator::robot_attitude() const {
  // R_world_robot = R_world_imu · R_imu_robot.
  return (filter_.orientation() * q_imu_robot_).normalized();
}

Eigen::Vector3d PriorIntegrator::body_velocity_at(double t) {
  if (!velocity_) {
    stale_steps_++;
    // The streams start unevenly (an IMU sample or two before the first wheel sample is normal): only a wheel
    // stream still missing wheel_timeout after the first IMU pose is worth a warning.
    if (!first_query_) first_query_ = t;
    if (t - *first_query_ > opt_.wheel_timeout)
      warnings_->warn("wheel_missing", [&] {
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "no wheel odometry %.2f s after the first IMU sample: the prior holds its position until the "
                      "first wheel sample",
                      t - *first_query_);
        return std::string(buf);
      });
    return Eigen::Vector3d::Zero();
  }
  if (!velocity_fresh(t)) {
    stale_steps_++;
    warnings_->warn("wheel_stale", [&] {
      char buf[160];
      std::snprintf(buf, sizeof buf, "wheel odometry stale (%.3f s old at t=%.6f s): the prior holds its position",
                    t - velocity_->t, t);
      return std::string(buf);
    });
    return Eigen::Vector3d::Zero();
  }
  return velocity_->linear;
}

Eigen::Vector3d PriorIntegrator::fresh_velocity(double t) const {
  if (!velocity_fresh(t)) return Eigen::Vector3d::Zero();
  return velocity_->linear;
}

ImuSample PriorIntegrator::compensated(const ImuSample& s) const {
  const Eigen::Matrix3d R_ri = opt_.robot_to_imu.linear();
  Eigen::Vector3d a_robot = Eigen::Vector3d::Zero();  // the robot's own acceleration, robot frame
  if (opt_.compensate_centripetal) {
    const Eigen::Vector3d w = R_ri * (s.gyro - filter_.gyro_bias());  // robot frame
    const Eigen::Vector3d r = opt_.robot_to_imu.translation();
    a_robot += w.cross(fresh_velocity(s.t) + w.cross(r));
  }
  if (opt_.compensate_linear_acceleration && acceleration_ && s.t - acceleration_->t <= opt_.wheel_timeout)
    a_robot += acceleration_->linear;
  ImuSample out = s;
  out.accel = s.accel - R_ri.transpose() * a_robot;
  return out;
}

int PriorIntegrator::add_imu(const ImuSample& s) {
  if (!std::isfinite(s.t) || !s.gyro.allFinite() || !s.accel.allFinite()) {
    filter_.update(s);  // counts and warns
    return 0;
  }
  std::optional<double> last;
  if (!init_window_.empty()) last = init_window_.back().t;
  else if (filter_.initialized()) last = filter_.time();
  const auto held = imu_gate_.held_time();
  int added = 0;
  const JumpVerdict verdict = imu_gate_.push(s, last, [&](const ImuSample& x) { add_imu_now(x, added); });
  if (held && last) warn_jump(*warnings_, "imu", verdict, *held, *last);
  return added;
}

void PriorIntegrator::finish() {
  for (const auto& [stream, t] : {std::pair{"wheel", wheel_gate_.flush()}, std::pair{"imu", imu_gate_.flush()}})
    if (t) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "%s sample stamped %.6f s, the stream's last, dropped: it came after a jump of more than "
                    "prior.max_time_jump and nothing followed to show it was no mis-stamp",
                    stream, *t);
      warnings_->warn(std::string(stream) + "_last_held", buf);
    }
}

void PriorIntegrator::add_imu_now(const ImuSample& s, int& added) {
  if (!filter_.initialized()) {
    // (Non-finite samples never get here: they would poison the gravity mean.)
    if (!init_window_.empty() && !(s.t > init_window_.back().t)) {
      // Far before the window: either the window began with mis-stamped samples (the gate cannot judge the first
      // ones: a driver's first messages on another clock), or this one is a glitch. A run of such samples that
      // continue from each other (three, or the first sample alone) says the window was wrong: it starts again
      // from here rather than reject every sample that follows.
      const bool far = init_window_.back().t - s.t > opt_.max_time_jump;
      if (far) {
        const bool continues = init_behind_run_ > 0 && s.t > init_behind_last_ && s.t - init_behind_last_ <= opt_.max_time_jump;
        init_behind_run_ = continues ? init_behind_run_ + 1 : 1;
        init_behind_last_ = s.t;
      }
      if (far && (init_window_.size() == 1 || init_behind_run_ >= 3)) {
        warnings_->warn("imu_time_glitch", "IMU initialisation window restarted: its samples were stamped " +
                                               std::to_string(init_window_.back().t - s.t) + " s after this one");
        clear_init_window();
      } else {
        warnings_->warn("imu_out_of_order", "IMU sample rejected during initialisation: not after the previous one");
        return;
      }
    }
    init_behind_run_ = 0;
    init_window_.push_back(s);
    init_compensated_.push_back(compensated(s));  // with the wheel velocity known at this sample's time
    if (static_cast<int>(init_window_.size()) < std::max(1, opt_.madgwick.init_samples)) return;
    try {
      stationary_start_ = filter_.initialize(init_compensated_, wheels_moved());
    } catch (const Error& e) {
      // A driver warming up (zero or garbage accelerations for its first messages) must not end the run: the
      // window is dropped and the next init_samples samples are tried. A sensor that never reads gravity keeps
      // the prior uninitialised, and this warning says why.
      warnings_->warn("imu_init_rejected", std::string(e.what()) + " (window dropped; trying the next samples)");
      clear_init_window();
      return;
    }
    // The world frame's yaw is arbitrary without a magnetometer: anchor it to the robot's heading at the
    // start (an IMU mounted with a yaw offset would otherwise start the robot at that yaw).
    const double yaw0 = yaw_of(robot_attitude().toRotationMatrix());
    filter_.set_orientation(Eigen::Quaterniond(Eigen::AngleAxisd(-yaw0, Eigen::Vector3d::UnitZ())) * filter_.orientation());
    traj_.push(filter_.time(), Isometry3(Eigen::Translation3d(position_) * robot_attitude()));
    // The rest of the window is integrated now (its translation with the newest wheel velocity: the window
    // is 0.2 s long by default).
    for (std::size_t i = 1; i < init_window_.size(); ++i) step(init_window_[i]);
    added += static_cast<int>(init_window_.size());
    clear_init_window();
    return;
  }
  const std::size_t before = traj_.size();
  step(s);
  added += static_cast<int>(traj_.size() - before);
}

void PriorIntegrator::step(const ImuSample& s) {
  const double t_prev = filter_.time();
  const Eigen::Quaterniond q_prev = robot_attitude();
  if (filter_.update(compensated(s)) == MadgwickFilter::Step::Rejected) return;
  const double dt = s.t - t_prev;
  const Eigen::Quaterniond q_now = robot_attitude();
  // Displacement over the step: body velocity rotated by the mid-step attitude (second-order accurate on
  // an arc), integrated in 3-D so that a slope shows up as height (report §3.1). A step longer than
  // max_dt (an IMU gap) is cut into max_dt pieces along the attitude's geodesic, so that a turn through the
  // gap is not flattened into one straight chord.
  const Eigen::Vector3d v = body_velocity_at(s.t);
  const double gap = std::max(0.0, dt - opt_.madgwick.max_dt);
  unseen_.translation_blind_s += velocity_fresh(s.t) ? gap : dt;
  unseen_.imu_gap_s += gap;
  unseen_.travelled_m += v.norm() * dt;
  // (At most 1000 pieces: a wildly wrong stamp must not stall the loop; the gap is reported anyway.)
  const int pieces = static_cast<int>(std::clamp(std::ceil(dt / opt_.madgwick.max_dt - 1e-9), 1.0, 1000.0));
  for (int j = 0; j < pieces; ++j)
    position_ += (q_prev.slerp((j + 0.5) / pieces, q_now) * v) * (dt / pieces);
  traj_.push(s.t, Isometry3(Eigen::Translation3d(position_) * q_now));
  unseen_history_.emplace_back(s.t, unseen_);
  // Keep the entry at or before the horizon, so that any t within the last 30 s finds its own value.
  while (unseen_history_.size() > 2 && unseen_history_[1].first <= s.t - 30.0) unseen_history_.pop_front();
}

}  // namespace wiln::prior

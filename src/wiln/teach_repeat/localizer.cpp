#include "wiln/teach_repeat/localizer.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include "wiln/core/error.hpp"

namespace wiln::teach_repeat {

namespace {
// Products of many isometries drift off SO(3) in the last digits; re-project the rotation.
Isometry3 clean(const Isometry3& T) {
  Isometry3 out = T;
  out.linear() = orthonormalized(T.rotation());
  return out;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

LocalizationChecks read_localization_checks(config::Section s) {
  LocalizationChecks c;
  c.min_overlap = s.number("min_overlap", c.min_overlap, 0.0, 1.0);
  c.min_reading_points = s.integer("min_reading_points", c.min_reading_points, 0, 10000000);
  c.max_jump_translation = s.number("max_jump_translation", c.max_jump_translation, 1e-3, 100.0);
  c.max_jump_rotation = s.number("max_jump_rotation", c.max_jump_rotation, 1e-4, 3.2);
  c.drift_per_metre = s.number("drift_per_metre", c.drift_per_metre, 0.0, 1.0);
  c.blind_speed = s.number("blind_speed", c.blind_speed, 0.0, 20.0);
  c.blind_yaw_rate = s.number("blind_yaw_rate", c.blind_yaw_rate, 0.0, 10.0);
  c.max_widening_translation = s.number("max_widening_translation", c.max_widening_translation, 0.0, 100.0);
  c.max_widening_rotation = s.number("max_widening_rotation", c.max_widening_rotation, 0.0, 3.2);
  s.finish();
  return c;
}

Localizer::Localizer(LocalizerConfig config)
    : config_(std::move(config)),
      integrator_(config_.prior.integrator, &warnings_),
      deskewer_(config_.prior.deskew, config_.prior.robot_to_lidar, &warnings_),
      icp_(config_.icp) {}

double Localizer::prior_newest() const {
  if (integrator_.trajectory().empty()) return -INFINITY;
  return integrator_.trajectory().end_time();
}

void Localizer::initialize(const Isometry3& map_robot, double t, bool dead_reckoned) {
  map_odom_ = clean(map_robot * integrator_.trajectory().at(t).inverse());
  if (!initialized_ || !dead_reckoned) anchor(t);
  initialized_ = true;
}

Isometry3 Localizer::robot_pose(double t) const { return map_odom_ * integrator_.trajectory().at(t); }

SweepLocalization Localizer::localize(PointCloud& sweep, std::shared_ptr<const registration::Reference> reference) {
  if (!initialized_) throw Error("localizer: localize() before initialize()");
  SweepLocalization out;
  out.t = sweep.stamp;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    out.deskew = deskewer_.apply(sweep, integrator_.trajectory());
    out.t = sweep.stamp;
  } catch (const Error& e) {
    out.cause = std::string("deskew: ") + e.what();
    return out;
  }
  out.deskew_ms = ms_since(t0);
  try {
    out.prior_map_lidar = lidar_pose(out.t);
  } catch (const Error& e) {
    out.cause = std::string("prior: ") + e.what();
    return out;
  }
  out.map_lidar = out.prior_map_lidar;
  out.map_robot = out.prior_map_lidar * config_.prior.robot_to_lidar.inverse();
  out.has_pose = true;
  {
    const LocalizationChecks& c = config_.checks;
    out.unseen = integrator_.unseen_at(out.t) - anchor_;
    const auto& u = out.unseen;
    out.bound_translation =
        c.max_jump_translation +
        std::min(c.max_widening_translation,
                 c.drift_per_metre * std::max(0.0, u.travelled_m) +
                     c.blind_speed * std::max(0.0, u.translation_blind_s));
    out.bound_rotation =
        c.max_jump_rotation + std::min(c.max_widening_rotation, c.blind_yaw_rate * std::max(0.0, u.imu_gap_s));
  }
  if (!reference) {
    out.cause = "no reference map";
    return out;
  }
  const auto t1 = std::chrono::steady_clock::now();
  icp_.set_reference(std::move(reference));
  out.icp = icp_.register_reading(sweep, out.prior_map_lidar);
  out.icp_ms = ms_since(t1);

  std::ostringstream why;
  if (!out.icp.usable()) {
    why << "icp " << registration::to_string(out.icp.stop_reason) << ": " << out.icp.message;
  } else {
    const Isometry3 jump = out.prior_map_lidar.inverse() * out.icp.transform;
    out.jump_translation = jump.translation().norm();
    out.jump_rotation = rotation_angle(jump.rotation());
    if (out.icp.reading_points < config_.checks.min_reading_points) {
      why << "only " << out.icp.reading_points << " reading points after the filters (min_reading_points "
          << config_.checks.min_reading_points << "): too few to constrain the pose";
    } else if (out.icp.overlap < config_.checks.min_overlap) {
      why << "overlap " << out.icp.overlap << " below " << config_.checks.min_overlap;
    } else if (out.jump_translation > out.bound_translation || out.jump_rotation > out.bound_rotation) {
      why << "jump of " << out.jump_translation << " m / " << out.jump_rotation << " rad between prior and ICP (bounds "
          << out.bound_translation << " m / " << out.bound_rotation << " rad after " << out.unseen.travelled_m
          << " m";
      if (out.unseen.translation_blind_s > 0) why << ", the prior blind for " << out.unseen.translation_blind_s << " s";
      why << ")";
    }
  }
  out.cause = why.str();
  if (!out.cause.empty()) return out;

  out.accepted = true;
  out.map_lidar = clean(out.icp.transform);
  out.map_robot = out.map_lidar * config_.prior.robot_to_lidar.inverse();
  // New correction: the estimate at t replaces the prior's map pose at t.
  map_odom_ = clean(out.map_robot * integrator_.trajectory().at(out.t).inverse());
  anchor(out.t);
  return out;
}

}  // namespace wiln::teach_repeat

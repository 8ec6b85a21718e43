#pragma once
// The `prior:` configuration section (defaults and comments: config/wiln.yaml). Every key is read through
// config::Section, so a misspelt key is an error, not a silently ignored setting.
#include "wiln/core/config.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/prior/deskew.hpp"
#include "wiln/prior/prior_integrator.hpp"

namespace wiln::prior {

struct PriorConfig {
  IntegratorOptions integrator;  // madgwick, odometry, trajectory, robot_to_imu, wheel_timeout
  Isometry3 robot_to_lidar = Isometry3::Identity();
  DeskewOptions deskew;
};

// Reads (and finish()es) the section; an absent section gives every default.
PriorConfig read_prior_config(config::Section section);
// Loads FILE and reads its top-level `prior:` section (other top-level sections are left to their modules).
PriorConfig load_prior_config(const std::string& path);

}  // namespace wiln::prior

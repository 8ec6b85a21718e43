#pragma once
// The offline prior: IMU and wheel streams merged in time order through PriorIntegrator, and the
// trajectory written as TUM text. The entry point of `wiln prior` and of the real-data tests.
#include <filesystem>
#include <string>
#include <vector>

#include "wiln/prior/prior_config.hpp"
#include "wiln/prior/sample_csv.hpp"

namespace wiln::prior {

// Feeds every sample in time order (a wheel sample at the same time as an IMU sample goes first).
PriorIntegrator run_prior(const std::vector<ImuSample>& imu, const WheelData& wheels, const IntegratorOptions& options,
                          Warnings* warnings = nullptr);

// "t x y z qx qy qz qw", one line per pose, T_world_<frame> with frame = robot · T_robot_frame (identity:
// the robot frame). Written to a temporary file beside `path`, then renamed. Throws FileError.
void write_tum(const std::filesystem::path& path, const TrajectoryBuffer& trajectory,
               const Isometry3& T_robot_frame = Isometry3::Identity());

}  // namespace wiln::prior

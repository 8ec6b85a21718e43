#pragma once
// IMU and wheel CSV files for the offline prior (`wiln prior`).
//
// Layouts (comma-separated; a header line names the columns, in any order, extra columns ignored; names are
// case-insensitive):
//   IMU     time, wx, wy, wz, ax, ay, az          BorealTC's imu_XX.csv: s, rad/s, m/s²
//           (also accepted: t/stamp for time, gx gy gz for the rates)
//   wheels  time, velL, velR                      BorealTC's pro_XX.csv (curL, curR ignored): s, m/s
//           (also: left/right, v_left/v_right)
//   body    time, vx, wz   [vy, vz optional]      body velocities as nav_msgs/Odometry twist: m/s, rad/s
//           (also: v for vx, w/omega for wz)
// Without a header (first line all numbers) the plain layout is positional: IMU "t wx wy wz ax ay az",
// wheels "t v_left v_right". Blank lines are skipped; times must strictly increase.
//
// Every problem — a non-number, NaN/inf, a wrong column count (a truncated last line included), a
// duplicated or earlier time, a missing column — throws wiln::FileError naming the file and the line.
#include <filesystem>
#include <vector>

#include "wiln/prior/samples.hpp"

namespace wiln::prior {

std::vector<ImuSample> read_imu_csv(const std::filesystem::path& path);

struct WheelData {
  std::vector<WheelSample> wheels;  // left/right layout
  std::vector<BodyVelocity> body;   // body-velocity layout
};
WheelData read_wheels_csv(const std::filesystem::path& path);

// The same, from text in memory (`name` is used in messages).
std::vector<ImuSample> parse_imu_csv(const std::string& text, const std::string& name);
WheelData parse_wheels_csv(const std::string& text, const std::string& name);

}  // namespace wiln::prior

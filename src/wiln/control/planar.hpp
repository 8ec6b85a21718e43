#pragma once
// The planar pose x_2D of the report §3.4: the estimated robot pose 𝒢←ℛ projected on the map's xy plane (x, y
// and the heading of the robot's x axis), which is what the path follower uses.
#include <cmath>
#include <numbers>

#include "wiln/core/transform.hpp"

namespace wiln::control {

struct Pose2D {
  double x = 0, y = 0, yaw = 0;  // m, m, rad (map frame 𝒢)
};

// Angle wrapped to (−π, π].
inline double wrap_angle(double a) {
  a = std::remainder(a, 2 * std::numbers::pi);
  return a <= -std::numbers::pi ? a + 2 * std::numbers::pi : a;
}

// x_2D of a 3-D pose: the translation's x, y and the yaw of R = Rz(yaw)·Ry(pitch)·Rx(roll), i.e. the heading of
// the robot's x axis projected on the xy plane (a pitched robot on a slope keeps its heading).
inline Pose2D planar(const Isometry3& pose) {
  return {pose.translation().x(), pose.translation().y(), yaw_of(pose.linear())};
}

}  // namespace wiln::control

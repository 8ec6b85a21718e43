#pragma once
// Timestamped sensor samples the prior consumes. Times are seconds on one clock shared by every stream
// (the IMU's); the CSV readers and the ROS readers convert to this.
#include <Eigen/Core>

namespace wiln::prior {

// One IMU reading in the IMU frame: angular rate (rad/s) and specific force (m/s², +g upward at rest, as
// sensor_msgs/Imu reports it).
struct ImuSample {
  double t = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

// Left / right wheel (or track) ground speeds, m/s, positive forward.
struct WheelSample {
  double t = 0;
  double left = 0;
  double right = 0;
};

// Body-frame velocity of the robot frame, as nav_msgs/Odometry's twist gives it (linear m/s, yaw rate rad/s).
struct BodyVelocity {
  double t = 0;
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();
  double yaw_rate = 0;
};

}  // namespace wiln::prior

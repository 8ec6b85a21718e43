#pragma once
// A simulator run folder (`wiln sim drive --out RUN`, format wiln-sim-run v1, docs/sim.md) as a ROS 1 bag
// with the message types of a real robot's recording, plus the ground truth, so that simulated and real
// recordings take one path through wiln (docs/ros.md, "Simulator bags"):
//
//   /lidar/points        sensor_msgs/PointCloud2   frame lidar; x y z intensity ring (uint16) time (float32 s
//                                                  from the stamp = sweep start); only sweeps written as PLY
//   /imu/data            sensor_msgs/Imu           frame imu; no orientation (covariance[0] = −1)
//   /wheel_odom          nav_msgs/Odometry         odom → base_link; twist v = (l + r)/2, ω = (r − l)/B from
//                                                  the track speeds, pose = their planar dead reckoning
//   /gnss/fix            sensor_msgs/NavSatFix     world ENU → WGS 84 around `origin`; covariance σ² (diagonal)
//   /ground_truth/odom   nav_msgs/Odometry         world → base_link at every physics step; twist in
//                                                  base_link from the poses (central differences)
//   /tf_static           tf2_msgs/TFMessage        base_link → lidar, base_link → imu (the manifest's extrinsics)
//
// ROS time = simulated time + epoch (ROS time has no zero or negative stamps).
#include <filesystem>
#include <functional>
#include <string>

#include "wiln/bag/writer.hpp"
#include "wiln/core/transform.hpp"

namespace wiln::bag {

struct SimBagOptions {
  double epoch = 1e9;  // s added to the simulated clock (default: 2001-09-09T01:46:40Z)
  Compression compression = Compression::Lz4;
  // WGS 84 position of the simulated world's origin (the garage); default: Forêt Montmorency, Québec.
  double origin_latitude = 47.3215, origin_longitude = -71.1473, origin_altitude = 670;
  std::function<void(double fraction)> progress;
};

struct SimBagSummary {
  std::int64_t clouds = 0, imu = 0, wheel_odom = 0, fixes = 0, ground_truth = 0, messages = 0;
  double start = 0, end = 0;  // ROS time, s
};

// Reads RUN (throws FileError for a missing or malformed file) and writes the bag atomically.
SimBagSummary write_sim_bag(const std::filesystem::path& run_dir, const std::filesystem::path& bag,
                            const SimBagOptions& options = {});

// Planar dead reckoning of left / right track speeds, as a diff-drive controller publishes its odometry
// (odom → base_link; heading at each step's midpoint). Used for the bags' and the wiln_sim node's /wheel_odom.
class TrackOdometry {
 public:
  explicit TrackOdometry(double track_width);  // m; throws wiln::Error unless positive
  // Advances to time t with the sample's speeds (m/s); the first sample only sets the time. Returns the pose.
  const Isometry3& add(double t, double left, double right);
  double v() const { return v_; }          // body twist of the last sample: (l + r) / 2
  double omega() const { return omega_; }  // (r − l) / B
  const Isometry3& pose() const { return pose_; }

 private:
  double track_width_, t_ = 0, x_ = 0, y_ = 0, yaw_ = 0, v_ = 0, omega_ = 0;
  bool started_ = false;
  Isometry3 pose_ = Isometry3::Identity();
};

// WGS 84 latitude, longitude (deg), altitude (m) of a local east-north-up offset from an origin: the inverse
// of enu_of() (reader.hpp).
Eigen::Vector3d geodetic_of(const Eigen::Vector3d& enu, double lat0_deg, double lon0_deg, double alt0);

}  // namespace wiln::bag

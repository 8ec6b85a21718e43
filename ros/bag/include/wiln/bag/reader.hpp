#pragma once
// ROS 1 bag reading for wiln (rosbag_storage, no roscore). This header has no ROS include: the adapter
// converts every message to wiln's own types, so the rest of wiln (and its users) never see ROS.
//
//   sensor_msgs/PointCloud2  → wiln::PointCloud (x y z; intensity, ring and the per-point time as
//                              descriptor::kTime, seconds relative to PointCloud::stamp; see cloud.hpp)
//   sensor_msgs/Imu          → prior::ImuSample (angular_velocity, linear_acceleration)
//   nav_msgs/Odometry        → OdometrySample (pose and twist), prior::BodyVelocity via to_body_velocity()
//   sensor_msgs/NavSatFix    → FixSample
//   tf2_msgs/TFMessage       → TransformSample, one per transform (tf and tf_static; tf/tfMessage too)
//
// Times are seconds (double) from the message's header.stamp by default, or the bag's record time
// (StampSource::Record). Every problem throws wiln::FileError (corrupt, truncated or unreadable bag,
// naming the file and, when known, the byte offset) or wiln::Error (a topic that does not exist or has
// another type, a PointCloud2 without x/y/z, an out-of-order stamp, ...), the message naming the bag, the
// topic and the message index.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "wiln/bag/cloud.hpp"
#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/prior/samples.hpp"

namespace wiln::bag {

// ---- message types, ROS-free ----

struct OdometrySample {
  double t = 0;
  std::string frame_id, child_frame_id;
  Isometry3 pose = Isometry3::Identity();       // T_frame_child
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();   // twist, in child_frame_id (m/s)
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();  // rad/s
};
// The twist as the prior takes it (linear velocity, yaw rate).
prior::BodyVelocity to_body_velocity(const OdometrySample& o);

struct FixSample {
  double t = 0;
  std::string frame_id;
  int status = 0;                // sensor_msgs/NavSatStatus: -1 no fix, 0 fix, 1 SBAS, 2 GBAS
  double latitude = 0, longitude = 0, altitude = 0;  // deg, deg, m (WGS 84)
  double position_covariance[9] = {};                // m², ENU
  int covariance_type = 0;
  bool valid() const;  // status ≥ 0 and finite latitude / longitude
};

struct TransformSample {
  double t = 0;
  std::string parent, child;
  Isometry3 transform = Isometry3::Identity();  // T_parent_child
  bool is_static = false;  // from a tf_static topic
};

// ---- the bag as a whole ----

struct TopicInfo {
  std::string name;
  std::string type;  // e.g. "sensor_msgs/Imu"
  std::string md5sum;
  std::int64_t messages = 0;
  int connections = 0;
  double first_time = 0, last_time = 0;  // record (bag) time, s
  double frequency() const;              // messages / span (0 with fewer than 2 messages)
};

struct BagInfo {
  std::string path;
  int version_major = 0, version_minor = 0;
  std::uint64_t size_bytes = 0;
  double start_time = 0, end_time = 0;  // record time of the first and last message, s
  std::int64_t messages = 0;
  std::map<std::string, std::int64_t> chunks;  // compression ("none", "bz2", "lz4") → chunk count
  std::vector<TopicInfo> topics;               // sorted by name
  double duration() const { return end_time - start_time; }
  const TopicInfo* find(const std::string& topic) const;
};

// ---- reading ----

enum class StampSource { Header, Record };
enum class OutOfOrder { Error, Drop };

struct ReadOptions {
  StampSource stamps = StampSource::Header;
  // A stamp earlier than (or, for IMU, equal to) the previous one on the same topic. tf topics are not
  // checked (one topic carries many independent frames).
  OutOfOrder out_of_order = OutOfOrder::Error;
  CloudOptions cloud;  // PointCloud2 conversion
  // Decompress and check every chunk before the first read (once per BagReader): rosbag_storage trusts the
  // file and reads out of bounds on a corrupt chunk. Costs one more decompression of the bag; turn off only
  // for bags known to be sound.
  bool verify_chunks = true;
  // Called about every 1 % of the messages read and once at the end: messages done, messages to read.
  std::function<void(std::int64_t done, std::int64_t total)> progress;
};

// Counts of what was read and what was dropped, per topic.
struct TopicStats {
  std::int64_t messages = 0;
  std::int64_t dropped_out_of_order = 0;
  std::int64_t dropped_invalid = 0;   // e.g. a NavSatFix without a fix is kept; NaN IMU values are dropped
  std::int64_t points_dropped = 0;    // PointCloud2: NaN / inf / (0,0,0) points (CloudOptions::keep_invalid)
  std::string first_invalid;          // why the first dropped_invalid message was dropped (PointCloud2: its times)
};

// The callbacks for one pass over the bag. A topic is read when its callback is set; every listed topic must
// exist with the matching type, or open() throws before any message is read.
struct Subscriptions {
  std::map<std::string, std::function<void(PointCloud&&)>> clouds;
  std::map<std::string, std::function<void(const prior::ImuSample&)>> imu;
  std::map<std::string, std::function<void(const OdometrySample&)>> odometry;
  std::map<std::string, std::function<void(const FixSample&)>> fixes;
  std::map<std::string, std::function<void(const TransformSample&)>> transforms;  // tf or tf_static
};

// Whole streams, for small bags and tests. Empty topic name: not read.
struct Topics {
  std::string cloud, imu, odometry, fix;
  std::vector<std::string> tf;  // e.g. {"/tf", "/tf_static"}
};
struct BagData {
  std::vector<PointCloud> clouds;
  std::vector<prior::ImuSample> imu;
  std::vector<OdometrySample> odometry;
  std::vector<FixSample> fixes;
  std::vector<TransformSample> transforms;
};

// Not thread-safe: one reader per thread (each opens the file itself).
class BagReader {
 public:
  // Opens and indexes the bag. Throws FileError for a missing, unreadable, truncated or corrupt file.
  explicit BagReader(const std::filesystem::path& path);
  ~BagReader();
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  const BagInfo& info() const { return info_; }
  const std::string& path() const { return info_.path; }

  // Throws wiln::Error when `topic` is not in the bag ("... has no topic '/x'; topics: ...") or, when
  // `type` is non-empty, has another type.
  const TopicInfo& require(const std::string& topic, const std::string& type = "") const;

  // One pass in record-time order over the subscribed topics. Returns per-topic statistics.
  std::map<std::string, TopicStats> read(const Subscriptions& subs, const ReadOptions& options = {}) const;
  // Convenience: the listed topics' whole streams.
  BagData read_all(const Topics& topics, const ReadOptions& options = {},
                   std::map<std::string, TopicStats>* stats = nullptr) const;

 private:
  struct Impl;
  Impl* impl_;
  BagInfo info_;
};

// info of a bag without keeping it open.
BagInfo bag_info(const std::filesystem::path& path);
// The rosbag-info-like text of `wiln bag info`.
std::string format_info(const BagInfo& info);

// ---- GNSS helper ----

// Local east-north-up metres of (lat, lon, alt) around an origin fix: exact WGS 84 geodetic → ECEF → ENU.
Eigen::Vector3d enu_of(double lat_deg, double lon_deg, double alt, double lat0_deg, double lon0_deg, double alt0);

}  // namespace wiln::bag

#include "wiln/bag/writer.hpp"

#include <cmath>
#include <cstring>
#include <system_error>

#include "msgs.hpp"
#include "wiln/ros/convert.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"

namespace wiln::bag {

using namespace detail;

namespace {

ros::Time to_ros(double t, const std::string& what) { return rosmsg::to_ros_time(t, "bag writer: " + what); }
using rosmsg::set_pose;

}  // namespace

Compression compression_from_string(const std::string& s) {
  if (s == "none") return Compression::None;
  if (s == "bz2") return Compression::Bz2;
  if (s == "lz4") return Compression::Lz4;
  throw Error("unknown bag compression '" + s + "' (none, bz2, lz4)");
}

struct BagWriter::Impl {
  rosbag::Bag bag;
  bool open = false;
};

BagWriter::BagWriter(const std::filesystem::path& path, Compression compression)
    : impl_(std::make_unique<Impl>()), path_(path) {
  const auto dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::string tmp_name = path.filename().string();
  tmp_name.insert(0, 1, '.');
  tmp_name += ".tmp.";
  tmp_name += std::to_string(::getpid());
  tmp_ = dir / tmp_name;
  try {
    impl_->bag.open(tmp_.string(), rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    throw FileError::whole(path.string(), std::string("cannot create the bag: ") + e.what());
  }
  impl_->open = true;
  impl_->bag.setCompression(compression == Compression::Bz2   ? rosbag::compression::BZ2
                            : compression == Compression::Lz4 ? rosbag::compression::LZ4
                                                              : rosbag::compression::Uncompressed);
}

BagWriter::~BagWriter() {
  if (impl_ && impl_->open) {
    try {
      impl_->bag.close();
    } catch (...) {
    }
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void BagWriter::write_cloud(const std::string& topic, const PointCloud& cloud, double record_time) {
  const PointCloud2 msg = rosmsg::to_point_cloud2(cloud, "bag writer: " + topic);
  impl_->bag.write(topic, record_time < 0 ? msg.header.stamp : to_ros(record_time, topic), msg);
  ++messages_;
}

void BagWriter::write_imu(const std::string& topic, const prior::ImuSample& s, const std::string& frame_id,
                          double record_time) {
  Imu msg;
  msg.header.stamp = to_ros(s.t, topic);
  msg.header.frame_id = frame_id;
  msg.orientation.w = 1;
  msg.orientation_covariance[0] = -1;  // no orientation estimate
  msg.angular_velocity.x = s.gyro.x();
  msg.angular_velocity.y = s.gyro.y();
  msg.angular_velocity.z = s.gyro.z();
  msg.linear_acceleration.x = s.accel.x();
  msg.linear_acceleration.y = s.accel.y();
  msg.linear_acceleration.z = s.accel.z();
  impl_->bag.write(topic, record_time < 0 ? msg.header.stamp : to_ros(record_time, topic), msg);
  ++messages_;
}

void BagWriter::write_odometry(const std::string& topic, const OdometrySample& o, double record_time) {
  Odometry msg;
  msg.header.stamp = to_ros(o.t, topic);
  msg.header.frame_id = o.frame_id;
  msg.child_frame_id = o.child_frame_id;
  set_pose(msg.pose.pose, o.pose);
  msg.twist.twist.linear.x = o.linear.x();
  msg.twist.twist.linear.y = o.linear.y();
  msg.twist.twist.linear.z = o.linear.z();
  msg.twist.twist.angular.x = o.angular.x();
  msg.twist.twist.angular.y = o.angular.y();
  msg.twist.twist.angular.z = o.angular.z();
  impl_->bag.write(topic, record_time < 0 ? msg.header.stamp : to_ros(record_time, topic), msg);
  ++messages_;
}

void BagWriter::write_fix(const std::string& topic, const FixSample& f, double record_time) {
  NavSatFix msg;
  msg.header.stamp = to_ros(f.t, topic);
  msg.header.frame_id = f.frame_id;
  msg.status.status = static_cast<std::int8_t>(f.status);
  msg.status.service = 1;  // GPS
  msg.latitude = f.latitude;
  msg.longitude = f.longitude;
  msg.altitude = f.altitude;
  for (std::size_t j = 0; j < 9; ++j) msg.position_covariance[j] = f.position_covariance[j];
  msg.position_covariance_type = static_cast<std::uint8_t>(f.covariance_type);
  impl_->bag.write(topic, record_time < 0 ? msg.header.stamp : to_ros(record_time, topic), msg);
  ++messages_;
}

void BagWriter::write_transforms(const std::string& topic, const std::vector<TransformSample>& transforms,
                                 double record_time) {
  TFMessage msg;
  for (const auto& s : transforms) {
    TransformStamped t;
    t.header.stamp = to_ros(s.t, topic);
    t.header.frame_id = s.parent;
    t.child_frame_id = s.child;
    const Eigen::Quaterniond q(s.transform.linear());
    t.transform.translation.x = s.transform.translation().x();
    t.transform.translation.y = s.transform.translation().y();
    t.transform.translation.z = s.transform.translation().z();
    t.transform.rotation.x = q.x();
    t.transform.rotation.y = q.y();
    t.transform.rotation.z = q.z();
    t.transform.rotation.w = q.w();
    msg.transforms.push_back(t);
  }
  impl_->bag.write(topic, to_ros(record_time, topic), msg);
  ++messages_;
}

void BagWriter::close() {
  if (!impl_->open) return;
  try {
    impl_->bag.close();
  } catch (const std::exception& e) {
    impl_->open = false;
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
    throw FileError::whole(path_.string(), std::string("cannot finish the bag: ") + e.what());
  }
  impl_->open = false;
  io::commit_file(tmp_, path_);  // fsync, rename, fsync the folder
}

}  // namespace wiln::bag

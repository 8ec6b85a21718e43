#pragma once
// Writing ROS 1 bags from wiln types (no ROS include here), with the message types the reader takes:
// sensor_msgs/PointCloud2, sensor_msgs/Imu, nav_msgs/Odometry, sensor_msgs/NavSatFix, tf2_msgs/TFMessage.
// The bag is written to a temporary file beside `path` and renamed onto it by close(): a reader never sees a
// half-written bag, and a writer destroyed without close() (an exception, a crash) leaves no file at `path`.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "wiln/bag/reader.hpp"

namespace wiln::bag {

enum class Compression { None, Bz2, Lz4 };
Compression compression_from_string(const std::string& s);  // none | bz2 | lz4

class BagWriter {
 public:
  explicit BagWriter(const std::filesystem::path& path, Compression compression = Compression::Lz4);
  ~BagWriter();  // without close(): the temporary file is removed
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  // record_time < 0: the sample's own time. Times must be ≥ 1 ns (ROS time has no negative values).
  // PointCloud2 fields: x y z (float32), then every 1-D descriptor as float32 under its name, except
  // descriptor::kRing (uint16 `ring`) and descriptor::kTime (float32 `time`, seconds from the stamp, the
  // Velodyne convention); an n-D descriptor becomes float32 fields NAME_0 .. NAME_{n−1}.
  void write_cloud(const std::string& topic, const PointCloud& cloud, double record_time = -1);
  void write_imu(const std::string& topic, const prior::ImuSample& s, const std::string& frame_id,
                 double record_time = -1);
  void write_odometry(const std::string& topic, const OdometrySample& o, double record_time = -1);
  void write_fix(const std::string& topic, const FixSample& f, double record_time = -1);
  // One tf2_msgs/TFMessage holding every transform (stamps from each sample).
  void write_transforms(const std::string& topic, const std::vector<TransformSample>& transforms, double record_time);

  // Finishes the bag (index written), flushes it to disk and renames it onto `path`. Throws FileError.
  void close();
  std::int64_t messages() const { return messages_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::filesystem::path path_, tmp_;
  std::int64_t messages_ = 0;
};

}  // namespace wiln::bag

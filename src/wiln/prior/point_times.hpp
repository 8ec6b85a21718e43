#pragma once
// Per-point acquisition times of a lidar sweep. Drivers differ: Ouster writes `t` as integer nanoseconds
// from the scan stamp, Velodyne `time` as float seconds relative to the stamp (often negative, the stamp being
// the sweep's end), Hesai and Robosense `timestamp` as absolute seconds; wiln's own readers write
// descriptor::kTime in seconds relative to PointCloud::stamp. detect_point_times() finds the field and tells
// which of these it holds from its values, and returns every point's offset in seconds from cloud.stamp.
#include <optional>
#include <string>
#include <vector>

#include "wiln/core/point_cloud.hpp"

namespace wiln::prior {

enum class TimeUnit { Auto, Seconds, Nanoseconds, Absolute };

const char* to_string(TimeUnit u);
TimeUnit time_unit_from_string(const std::string& s);  // auto | seconds | nanoseconds | absolute

struct PointTimeOptions {
  TimeUnit unit = TimeUnit::Auto;
  // Descriptor names tried in order.
  std::vector<std::string> fields = {"time", "t", "timestamp", "time_offset", "offset_time"};
  // s: the longest plausible sweep; also bounds |offset| for relative units (a Velodyne stamp may be at the
  // end of the sweep: offsets then lie in [−sweep, 0]).
  double max_sweep = 1.0;
};

struct PointTimes {
  std::vector<double> offsets;  // s, relative to cloud.stamp, one per point
  TimeUnit unit = TimeUnit::Seconds;
  std::string field;
  double min = 0, max = 0;  // of offsets
};

// std::nullopt when the cloud has none of the fields. Throws wiln::Error for a field holding NaN, or values
// that fit no unit (message gives the field, its range and the stamp), or absolute stamps stored with too
// little precision.
std::optional<PointTimes> detect_point_times(const PointCloud& cloud, const PointTimeOptions& options = {});

}  // namespace wiln::prior

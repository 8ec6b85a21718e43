#pragma once
// sensor_msgs/PointCloud2 → wiln::PointCloud, without ROS types: CloudMessage mirrors the message's layout
// (the bag reader fills it from the message, the tests and fuzzers build it by hand).
//
// Fields (by name, any PointField numeric datatype, either byte order):
//   x, y, z      required → positions
//   intensity    → descriptor::kIntensity (also read from "reflectivity" when there is no intensity field)
//   ring         → descriptor::kRing (also "channel", "laser_id")
//   per-point time → descriptor::kTime, float seconds relative to PointCloud::stamp (= header.stamp), the
//                representation wiln's deskew (prior/point_times.hpp) reads, from the first field present of
//                  t           Ouster, uint32 nanoseconds from the stamp
//                  time        Velodyne, float32 seconds from the stamp (often negative)
//                  timestamp   Hesai and Robosense, float64 absolute seconds
//                  time_offset / offset_time (Livox-style offsets, ns when integer, s when floating)
//                A timestamp field holding small values (|v| < max_sweep) is taken as relative seconds;
//                one fitting neither is an error naming the field and its range.
// Invalid points (NaN / inf positions, and exact (0,0,0) "no return" points) are dropped and counted, as
// wiln's file readers do (core/io); keep_invalid keeps them. A NaN or inf time on a kept point is an error.
#include <cstdint>
#include <string>
#include <vector>

#include "wiln/core/error.hpp"
#include "wiln/core/point_cloud.hpp"

namespace wiln::bag {

struct CloudField {
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;  // sensor_msgs/PointField: 1 INT8 2 UINT8 3 INT16 4 UINT16 5 INT32 6 UINT32 7 FLOAT32 8 FLOAT64
  std::uint32_t count = 1;
};

struct CloudMessage {
  double stamp = 0;  // header.stamp, s
  std::string frame_id;
  std::uint32_t height = 1, width = 0;
  std::vector<CloudField> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;
  const std::uint8_t* data = nullptr;  // row_step × height bytes (not owned)
  std::size_t data_size = 0;
};

struct CloudOptions {
  bool keep_invalid = false;
  double max_sweep = 1.0;  // s: bound on |relative time| (and on |absolute − stamp|)
  // Other scalar fields to keep as descriptors under their own names (e.g. "reflectivity", "ambient").
  std::vector<std::string> extra_fields;
};

struct CloudStats {
  std::int64_t points_in_message = 0;
  std::int64_t dropped_non_finite = 0;
  std::int64_t dropped_zero = 0;
  std::string time_field;  // the field the per-point time came from ("" when none)
};

// An unusable per-point time in one message (a non-finite value, a span no sweep has): that message is bad, the
// stream is not — a reader drops it and goes on (a layout error is a wiln::Error: the stream itself is wrong).
struct CloudTimeError : Error {
  using Error::Error;
};

// `where` starts every error message (e.g. "BAG: /points message 12"). Throws wiln::Error for a layout that
// does not fit the data, a missing x/y/z, an unknown datatype; CloudTimeError for an unusable time field.
PointCloud convert_cloud(const CloudMessage& msg, const CloudOptions& options, const std::string& where,
                         CloudStats* stats = nullptr);

// Size in bytes of a PointField datatype (0 when unknown).
std::uint32_t datatype_size(std::uint8_t datatype);

}  // namespace wiln::bag

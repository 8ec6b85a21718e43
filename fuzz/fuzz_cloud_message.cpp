// libFuzzer harness for sensor_msgs/PointCloud2 → wiln::PointCloud (ros/bag/cloud.hpp), the parser every
// recorded lidar message of a user's bag goes through.
// Contract under test: convert_cloud returns a consistent cloud or throws wiln::Error; any other exception, a
// crash or a sanitizer report (a field read past the data, a size overflow) is a bug.
// Input layout (all little-endian; the rest of the input is the message data):
//   u8 flags (bit 0 is_bigendian, bit 1 keep_invalid, bit 2 keep "reflectivity" as an extra field)
//   u16 height, u16 width, u16 point_step, u32 row_step, u8 field count F (≤ 12), f64 stamp
//   F × (u8 name index, u16 offset, u8 datatype, u8 count)
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <string>

#include "wiln/bag/cloud.hpp"
#include "harness.hpp"
#include "wiln/core/error.hpp"

namespace {

using wiln::fuzz::bug;

// The names the converter looks for, and two it does not know.
constexpr const char* kNames[] = {"x",          "y",         "z",           "intensity", "reflectivity",
                                  "ring",       "channel",   "laser_id",    "t",         "time",
                                  "timestamp",  "time_offset", "offset_time", "ambient", "other"};

struct Cursor {
  const std::uint8_t* p;
  std::size_t n;
  bool take(void* out, std::size_t k) {
    if (n < k) return false;
    std::memcpy(out, p, k);
    p += k;
    n -= k;
    return true;
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Cursor c{data, size};
  std::uint8_t flags = 0, fields = 0;
  std::uint16_t height = 0, width = 0, point_step = 0;
  std::uint32_t row_step = 0;
  double stamp = 0;
  if (!c.take(&flags, 1) || !c.take(&height, 2) || !c.take(&width, 2) || !c.take(&point_step, 2) ||
      !c.take(&row_step, 4) || !c.take(&fields, 1) || !c.take(&stamp, 8))
    return 0;
  wiln::bag::CloudMessage msg;
  msg.stamp = stamp;
  msg.frame_id = "lidar";
  msg.height = height;
  msg.width = width;
  msg.point_step = point_step;
  msg.row_step = row_step;
  msg.is_bigendian = flags & 1;
  for (int f = 0; f < fields % 13; ++f) {
    std::uint8_t name = 0, datatype = 0, count = 0;
    std::uint16_t offset = 0;
    if (!c.take(&name, 1) || !c.take(&offset, 2) || !c.take(&datatype, 1) || !c.take(&count, 1)) return 0;
    msg.fields.push_back({kNames[name % std::size(kNames)], offset, datatype, count});
  }
  msg.data = c.p;
  msg.data_size = c.n;
  wiln::bag::CloudOptions options;
  options.keep_invalid = flags & 2;
  if (flags & 4) options.extra_fields.push_back("reflectivity");
  wiln::bag::CloudStats stats;
  wiln::PointCloud cloud;
  try {
    cloud = wiln::bag::convert_cloud(msg, options, "FUZZ", &stats);
  } catch (const wiln::Error&) {
    return 0;  // refused with a message: the contract
  }
  for (const auto& d : cloud.descriptors())
    if (d.data.cols() != cloud.size() || d.dim() <= 0) bug("descriptor size differs from the cloud size");
  if (stats.points_in_message - stats.dropped_non_finite - stats.dropped_zero != cloud.size())
    bug("stats do not add up");
  if (stats.points_in_message > static_cast<std::int64_t>(height) * width) bug("more points than the layout holds");
  if (!options.keep_invalid && cloud.count_invalid().total() != 0) bug("invalid point kept");
  if (cloud.has(wiln::descriptor::kTime)) {
    const auto& t = cloud.descriptor(wiln::descriptor::kTime);
    for (Eigen::Index i = 0; i < t.cols(); ++i)
      if (!std::isfinite(t(0, i))) bug("non-finite point time");
  }
  ++wiln::fuzz::accepted;
  return 0;
}

// PointCloud2 layouts → wiln::PointCloud (ros/bag/include/wiln/bag/cloud.hpp), on messages built by hand:
// the four drivers' per-point time fields, NaN and no-return points, byte order, broken layouts.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "ros_test_util.hpp"
#include "wiln/bag/cloud.hpp"
#include "wiln/core/error.hpp"
#include "wiln/prior/point_times.hpp"

namespace {

using namespace wiln;
using namespace wiln::bag;
using wiln::test::error_of;

// A cloud message with the given fields (name, datatype), packed in order, filled by set().
struct Builder {
  CloudMessage msg;
  std::vector<std::uint8_t> bytes;
  bool big = false;
  Builder(std::vector<std::pair<std::string, std::uint8_t>> fields, std::uint32_t n, double stamp = 1700000000.25) {
    msg.stamp = stamp;
    msg.width = n;
    for (const auto& [name, dt] : fields) {
      msg.fields.push_back({name, msg.point_step, dt, 1});
      msg.point_step += datatype_size(dt);
    }
    msg.row_step = msg.point_step * n;
    bytes.assign(msg.row_step, 0);
  }
  template <class T>
  void set(std::uint32_t i, const std::string& field, T v) {
    for (const auto& f : msg.fields)
      if (f.name == field) {
        std::uint8_t b[sizeof(T)];
        std::memcpy(b, &v, sizeof(T));
        if (big) std::reverse(b, b + sizeof(T));
        std::memcpy(bytes.data() + i * msg.point_step + f.offset, b, sizeof(T));
        return;
      }
    FAIL() << "no field " << field;
  }
  void xyz(std::uint32_t i, float x, float y, float z) {
    set(i, "x", x);
    set(i, "y", y);
    set(i, "z", z);
  }
  const CloudMessage& get() {
    msg.data = bytes.data();
    msg.data_size = bytes.size();
    msg.is_bigendian = big;
    return msg;
  }
};

constexpr std::uint8_t U8 = 2, U16 = 4, U32 = 6, F32 = 7, F64 = 8;

TEST(Cloud, OusterNanosecondsTAndRing) {
  Builder b({{"x", F32}, {"y", F32}, {"z", F32}, {"intensity", F32}, {"t", U32}, {"reflectivity", U16},
             {"ring", U8}},
            3);
  for (std::uint32_t i = 0; i < 3; ++i) {
    b.xyz(i, 1.0f + static_cast<float>(i), 2, 3);
    b.set(i, "intensity", 10.0f * static_cast<float>(i));
    b.set(i, "t", static_cast<std::uint32_t>(i * 50'000'000u));  // 0, 50, 100 ms
    b.set(i, "ring", static_cast<std::uint8_t>(i + 60));
  }
  CloudStats st;
  const PointCloud c = convert_cloud(b.get(), {}, "test", &st);
  ASSERT_EQ(c.size(), 3);
  EXPECT_EQ(st.time_field, "t");
  EXPECT_DOUBLE_EQ(c.stamp, 1700000000.25);
  EXPECT_FLOAT_EQ(c.point(2).x(), 3.0f);
  EXPECT_FLOAT_EQ(c.descriptor(descriptor::kIntensity)(0, 1), 10.0f);
  EXPECT_FLOAT_EQ(c.descriptor(descriptor::kRing)(0, 2), 62.0f);
  EXPECT_FLOAT_EQ(c.descriptor(descriptor::kTime)(0, 2), 0.1f);
  EXPECT_FALSE(c.has("reflectivity"));  // only on request
  CloudOptions o;
  o.extra_fields = {"reflectivity"};
  EXPECT_TRUE(convert_cloud(b.get(), o, "test").has("reflectivity"));
  // wiln's deskew reads the converted times as seconds relative to the stamp.
  const auto pt = prior::detect_point_times(c);
  ASSERT_TRUE(pt.has_value());
  EXPECT_EQ(pt->unit, prior::TimeUnit::Seconds);
  EXPECT_NEAR(pt->max, 0.1, 1e-7);
}

TEST(Cloud, VelodyneFloatSecondsTime) {
  Builder b({{"x", F32}, {"y", F32}, {"z", F32}, {"intensity", F32}, {"ring", U16}, {"time", F32}}, 2);
  b.xyz(0, 1, 1, 1);
  b.xyz(1, 2, 2, 2);
  b.set(0, "time", -0.099f);  // stamp at the end of the sweep
  b.set(1, "time", 0.0f);
  b.set(1, "ring", static_cast<std::uint16_t>(31));
  CloudStats st;
  const PointCloud c = convert_cloud(b.get(), {}, "test", &st);
  EXPECT_EQ(st.time_field, "time");
  EXPECT_FLOAT_EQ(c.descriptor(descriptor::kTime)(0, 0), -0.099f);
  EXPECT_FLOAT_EQ(c.descriptor(descriptor::kRing)(0, 1), 31.0f);
}

TEST(Cloud, HesaiAndRobosenseAbsoluteTimestamp) {
  const double stamp = 1700000000.25;
  Builder b({{"x", F32}, {"y", F32}, {"z", F32}, {"intensity", U8}, {"timestamp", F64}, {"ring", U16}}, 3, stamp);
  for (std::uint32_t i = 0; i < 3; ++i) {
    b.xyz(i, 5, 0, 0);
    b.set(i, "timestamp", stamp + 0.00001234 + 0.04 * i);
  }
  CloudStats st;
  const PointCloud c = convert_cloud(b.get(), {}, "test", &st);
  EXPECT_EQ(st.time_field, "timestamp");
  // Subtracted in double before the float: exact to the absolute double's own resolution (2.4e-7 s at 1.7e9 s),
  // where a float of the absolute time would be off by minutes.
  EXPECT_NEAR(c.descriptor(descriptor::kTime)(0, 0), 0.00001234, 3e-7);
  EXPECT_NEAR(c.descriptor(descriptor::kTime)(0, 2), 0.08001234, 1e-7);
  // Some Robosense drivers stamp the cloud with the last point: offsets then are negative.
  Builder r({{"x", F32}, {"y", F32}, {"z", F32}, {"timestamp", F64}}, 2, stamp);
  r.xyz(0, 1, 0, 0);
  r.xyz(1, 1, 0, 0);
  r.set(0, "timestamp", stamp - 0.1);
  r.set(1, "timestamp", stamp);
  const PointCloud rc = convert_cloud(r.get(), {}, "test");
  EXPECT_NEAR(rc.descriptor(descriptor::kTime)(0, 0), -0.1, 1e-7);
  // A timestamp field far from the stamp and too large to be an offset.
  Builder w({{"x", F32}, {"y", F32}, {"z", F32}, {"timestamp", F64}}, 1, stamp);
  w.xyz(0, 1, 0, 0);
  w.set(0, "timestamp", stamp - 3600.0);
  const std::string e = error_of<Error>([&] { convert_cloud(w.get(), {}, "B: /p message 4"); });
  EXPECT_NE(e.find("B: /p message 4: PointCloud2 time field 'timestamp'"), std::string::npos) << e;
}

TEST(Cloud, NanAndZeroPointsDroppedAndCounted) {
  Builder b({{"x", F32}, {"y", F32}, {"z", F32}, {"t", U32}}, 5);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  b.xyz(0, 1, 2, 3);
  b.xyz(1, nan, nan, nan);  // Ouster: no return in an organised cloud
  b.xyz(2, 0, 0, 0);        // some drivers: (0,0,0)
  b.xyz(3, std::numeric_limits<float>::infinity(), 0, 1);
  b.xyz(4, 4, 5, 6);
  b.set(4, "t", 1000u);
  CloudStats st;
  const PointCloud c = convert_cloud(b.get(), {}, "test", &st);
  ASSERT_EQ(c.size(), 2);
  EXPECT_EQ(st.dropped_non_finite, 2);
  EXPECT_EQ(st.dropped_zero, 1);
  EXPECT_FLOAT_EQ(c.point(1).z(), 6.0f);
  EXPECT_FLOAT_EQ(c.descriptor(descriptor::kTime)(0, 1), 1e-6f);  // descriptors follow their points
  CloudOptions keep;
  keep.keep_invalid = true;
  EXPECT_EQ(convert_cloud(b.get(), keep, "test").size(), 5);
  // A NaN time on a kept point is an error (deskewing it would move the point to NaN).
  Builder t({{"x", F32}, {"y", F32}, {"z", F32}, {"time", F32}}, 1);
  t.xyz(0, 1, 1, 1);
  t.set(0, "time", nan);
  const std::string e = error_of<Error>([&] { convert_cloud(t.get(), {}, "here"); });
  EXPECT_NE(e.find("here: PointCloud2 time field 'time' is nan at point 0"), std::string::npos) << e;
}

TEST(Cloud, BigEndianAndDoublePositions) {
  Builder b({{"x", F64}, {"y", F64}, {"z", F64}, {"intensity", U16}}, 1);
  b.big = true;
  b.set(0, "x", 1.5);
  b.set(0, "y", -2.25);
  b.set(0, "z", 100.125);
  b.set(0, "intensity", static_cast<std::uint16_t>(300));
  const PointCloud c = convert_cloud(b.get(), {}, "test");
  EXPECT_FLOAT_EQ(c.point(0).x(), 1.5f);
  EXPECT_FLOAT_EQ(c.point(0).y(), -2.25f);
  EXPECT_FLOAT_EQ(c.point(0).z(), 100.125f);
  EXPECT_FLOAT_EQ(c.descriptor(descriptor::kIntensity)(0, 0), 300.0f);
}

// float64 positions are checked as they are stored (float32): beyond float range they are infinite, below it
// zero (fuzz_cloud_message found the first kept as an infinite point); both are dropped and counted like NaN
// and (0, 0, 0), or kept with keep_invalid.
TEST(Cloud, DoublePositionsOutsideFloatRangeAreInvalid) {
  Builder b({{"x", F64}, {"y", F64}, {"z", F64}}, 3);
  const double v[3][3] = {{1e300, 1, 1}, {1e-50, -1e-60, 1e-70}, {1.5, 2.5, 3.5}};
  for (int i = 0; i < 3; ++i) {
    b.set(i, "x", v[i][0]);
    b.set(i, "y", v[i][1]);
    b.set(i, "z", v[i][2]);
  }
  CloudStats st;
  const PointCloud c = convert_cloud(b.get(), {}, "test", &st);
  ASSERT_EQ(c.size(), 1);
  EXPECT_FLOAT_EQ(c.point(0).x(), 1.5f);
  EXPECT_EQ(st.dropped_non_finite, 1);
  EXPECT_EQ(st.dropped_zero, 1);
  EXPECT_EQ(c.count_invalid().total(), 0);
  CloudOptions keep;
  keep.keep_invalid = true;
  EXPECT_EQ(convert_cloud(b.get(), keep, "test").size(), 3);
}

TEST(Cloud, OrganisedCloudWithRowPadding) {
  Builder b({{"x", F32}, {"y", F32}, {"z", F32}}, 2);
  b.msg.height = 2;
  b.msg.row_step = b.msg.point_step * 2 + 8;  // padding at the end of each row
  b.bytes.assign(b.msg.row_step * 2, 0);
  const float v[4] = {1, 2, 3, 4};
  for (int r = 0; r < 2; ++r)
    for (int i = 0; i < 2; ++i) {
      std::uint8_t* p = b.bytes.data() + r * b.msg.row_step + i * b.msg.point_step;
      for (int k = 0; k < 3; ++k) std::memcpy(p + 4 * k, &v[2 * r + i], 4);
    }
  const PointCloud c = convert_cloud(b.get(), {}, "test");
  ASSERT_EQ(c.size(), 4);
  EXPECT_FLOAT_EQ(c.point(3).x(), 4.0f);
}

TEST(Cloud, BrokenLayoutsAndMissingXyz) {
  auto msg_of = [](std::vector<std::pair<std::string, std::uint8_t>> f) { return Builder(std::move(f), 4); };
  {
    Builder b = msg_of({{"x", F32}, {"y", F32}, {"intensity", F32}});
    const std::string e = error_of<Error>([&] { convert_cloud(b.get(), {}, "B: /p message 0"); });
    EXPECT_NE(e.find("B: /p message 0: PointCloud2 without field z (fields: x, y, intensity)"), std::string::npos) << e;
  }
  {
    Builder b = msg_of({{"a", F32}});
    const std::string e = error_of<Error>([&] { convert_cloud(b.get(), {}, "m"); });
    EXPECT_NE(e.find("without field x, y, z (fields: a)"), std::string::npos) << e;
  }
  {
    Builder b = msg_of({{"x", F32}, {"y", F32}, {"z", F32}});
    b.bytes.resize(b.bytes.size() - 1);  // data shorter than the layout
    const std::string e = error_of<Error>([&] { convert_cloud(b.get(), {}, "m"); });
    EXPECT_NE(e.find("data holds 47 bytes, layout needs 48"), std::string::npos) << e;
  }
  {
    Builder b = msg_of({{"x", F32}, {"y", F32}, {"z", F32}});
    b.msg.fields[2].offset = 10;  // z overlaps the end of the point
    const std::string e = error_of<Error>([&] { convert_cloud(b.get(), {}, "m"); });
    EXPECT_NE(e.find("field 'z' (offset 10) does not fit in point_step 12"), std::string::npos) << e;
  }
  {
    Builder b = msg_of({{"x", F32}, {"y", F32}, {"z", F32}});
    b.msg.fields[0].datatype = 9;
    const std::string e = error_of<Error>([&] { convert_cloud(b.get(), {}, "m"); });
    EXPECT_NE(e.find("field 'x' has unknown datatype 9"), std::string::npos) << e;
  }
  {
    Builder b = msg_of({{"x", F32}, {"y", F32}, {"z", F32}});
    b.msg.row_step = 8;
    const std::string e = error_of<Error>([&] { convert_cloud(b.get(), {}, "m"); });
    EXPECT_NE(e.find("row_step 8 < width 4 × point_step 12"), std::string::npos) << e;
  }
}

}  // namespace

// Bad bags and bad requests get one clear wiln::Error naming the problem: missing, empty, foreign, truncated,
// corrupt or unindexed files (made here from the real test1.bag, in a temporary folder), a topic that does
// not exist or has another type, out-of-order and zero stamps, a PointCloud2 without x/y/z.
#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <vector>

#include "msgs.hpp"
#include "ros_test_util.hpp"
#include "test_support.hpp"
#include "wiln/bag/reader.hpp"
#include "wiln/bag/writer.hpp"
#include "wiln/core/error.hpp"

namespace {

using namespace wiln;
using namespace wiln::bag;
using wiln::test::error_of;
using wiln::test::TempDir;

bool has(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }

// Reads every topic of the bag (deserialising each message).
void read_everything(const std::filesystem::path& p) {
  BagReader r(p);
  Subscriptions s;
  for (const auto& t : r.info().topics) {
    if (t.type == "sensor_msgs/Imu") s.imu[t.name] = [](const prior::ImuSample&) {};
    if (t.type == "nav_msgs/Odometry") s.odometry[t.name] = [](const OdometrySample&) {};
    if (t.type == "sensor_msgs/NavSatFix") s.fixes[t.name] = [](const FixSample&) {};
  }
  ReadOptions o;
  o.out_of_order = OutOfOrder::Drop;
  r.read(s, o);
}

TEST(BagErrors, MissingEmptyAndForeignFiles) {
  TempDir tmp;
  EXPECT_TRUE(has(error_of<FileError>([&] { BagReader r(tmp / "nope.bag"); }), "no such file"));
  EXPECT_TRUE(has(error_of<FileError>([&] { BagReader r(tmp.path()); }), "is a directory"));
  wiln::test::write_bytes(tmp / "empty.bag", "");
  const std::string e = error_of<FileError>([&] { BagReader r(tmp / "empty.bag"); });
  EXPECT_TRUE(has(e, "empty.bag") && has(e, "not a ROS 1 bag")) << e;
  wiln::test::write_bytes(tmp / "text.bag", "x,y,z\n1,2,3\n");
  EXPECT_TRUE(has(error_of<FileError>([&] { BagReader r(tmp / "text.bag"); }), "not a ROS 1 bag"));
  wiln::test::write_bytes(tmp / "v12.bag", "#ROSBAG V1.2\nwhatever");
  EXPECT_TRUE(has(error_of<FileError>([&] { BagReader r(tmp / "v12.bag"); }), "unsupported bag version"));
}

TEST(BagErrors, TruncatedRealBag) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  TempDir tmp;
  const std::string bytes = wiln::test::read_bytes(data_path_);
  ASSERT_GT(bytes.size(), 100000u);
  // A cut anywhere: in the magic line, the bag header, a chunk, the index at the end, one byte short.
  for (const std::size_t keep : {std::size_t{5}, std::size_t{13}, std::size_t{20}, std::size_t{4200},
                                 bytes.size() / 3, bytes.size() / 2, bytes.size() - 5000, bytes.size() - 1}) {
    SCOPED_TRACE("kept " + std::to_string(keep) + " of " + std::to_string(bytes.size()) + " bytes");
    const auto p = tmp / "cut.bag";
    wiln::test::write_bytes(p, bytes.substr(0, keep));
    const std::string e = error_of<FileError>([&] { read_everything(p); });
    EXPECT_TRUE(has(e, "cut.bag")) << e;
    EXPECT_TRUE(has(e, "truncated") || has(e, "not a ROS 1 bag")) << e;
  }
}

TEST(BagErrors, UnindexedBag) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  TempDir tmp;
  std::string bytes = wiln::test::read_bytes(data_path_);
  const auto at = bytes.find("index_pos=");
  ASSERT_NE(at, std::string::npos);
  std::memset(bytes.data() + at + 10, 0, 8);  // what an interrupted `rosbag record` leaves
  wiln::test::write_bytes(tmp / "open.bag", bytes);
  const std::string e = error_of<FileError>([&] { BagReader r(tmp / "open.bag"); });
  EXPECT_TRUE(has(e, "unindexed bag") && has(e, "rosbag reindex")) << e;
}

TEST(BagErrors, CorruptChunkData) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  TempDir tmp;
  const std::string bytes = wiln::test::read_bytes(data_path_);
  // Garbage written over compressed chunk data at several places: bz2 detects it (CRC) when the chunk is read.
  int detected = 0;
  for (const double where : {0.1, 0.3, 0.5, 0.7, 0.9}) {
    std::string bad = bytes;
    const std::size_t at = static_cast<std::size_t>(where * static_cast<double>(bytes.size()));
    for (std::size_t i = 0; i < 64; ++i) bad[at + i] = static_cast<char>(0x5a ^ (i * 37));
    const auto p = tmp / "bad.bag";
    wiln::test::write_bytes(p, bad);
    SCOPED_TRACE("garbage at byte " + std::to_string(at));
    const std::string e = error_of<FileError>([&] { read_everything(p); });
    EXPECT_TRUE(has(e, "bad.bag") && (has(e, "corrupt") || has(e, "truncated"))) << e;
    detected += !e.empty();
  }
  EXPECT_EQ(detected, 5);
}

TEST(BagErrors, AChunkDeclaringGigabytesIsCorruptNotAnAllocation) {
  // The uncompressed size in a chunk's header is damaged to ≈ 4 GiB: an error naming the bag, before any
  // allocation of that size (before, a bare std::bad_alloc or the OOM killer).
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  TempDir tmp;
  std::string bad = wiln::test::read_bytes(data_path_);
  const std::size_t chunk = bad.find("compression=bz2");
  ASSERT_NE(chunk, std::string::npos);
  const std::size_t size = bad.find("size=", chunk > 64 ? chunk - 64 : 0);
  ASSERT_NE(size, std::string::npos);
  ASSERT_LT(size, chunk + 64);
  for (int i = 0; i < 4; ++i) bad[size + 5 + static_cast<std::size_t>(i)] = static_cast<char>(i == 0 ? 0xf0 : 0xff);
  const auto p = tmp / "huge.bag";
  wiln::test::write_bytes(p, bad);
  const std::string e = error_of<FileError>([&] { read_everything(p); });
  std::printf("[ reported ] %s\n", e.c_str());
  EXPECT_TRUE(has(e, "huge.bag")) << e;
  EXPECT_TRUE(has(e, "not a plausible chunk") || has(e, "corrupt")) << e;
}

TEST(BagErrors, OneSweepWithUnusableTimesIsDroppedNotTheBag) {
  // Three sweeps, the middle one with a NaN per-point time (a driver's hiccup): the other two are read, the bad
  // one is counted with its reason (before, it ended the whole replay).
  TempDir tmp;
  const auto p = tmp / "sweeps.bag";
  {
    BagWriter w(p);
    for (int k = 0; k < 3; ++k) {
      PointCloud c(2);
      c.points() << 1, 2, 3, 4, 5, 6;
      c.stamp = 100.0 + 0.1 * k;
      c.frame = "lidar";
      auto& t = c.add_descriptor(descriptor::kTime, 1);
      t(0, 0) = 0.0f;
      t(0, 1) = k == 1 ? std::numeric_limits<float>::quiet_NaN() : 0.05f;
      w.write_cloud("/points", c);
    }
    w.close();
  }
  BagReader r(p);
  Subscriptions subs;
  std::vector<double> stamps;
  subs.clouds["/points"] = [&](PointCloud&& c) { stamps.push_back(c.stamp); };
  const auto stats = r.read(subs, {});
  ASSERT_EQ(stamps.size(), 2u);
  EXPECT_NEAR(stamps[0], 100.0, 1e-6);
  EXPECT_NEAR(stamps[1], 100.2, 1e-6);
  EXPECT_EQ(stats.at("/points").dropped_invalid, 1);
  EXPECT_TRUE(has(stats.at("/points").first_invalid, "is nan")) << stats.at("/points").first_invalid;
}

TEST(BagErrors, MissingTopicAndWrongType) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  BagReader r(data_path_);
  std::string e = error_of<Error>([&] { r.require("/velodyne_points"); });
  EXPECT_TRUE(has(e, "test1.bag") && has(e, "no topic '/velodyne_points'")) << e;
  EXPECT_TRUE(has(e, "/imu/data (sensor_msgs/Imu)")) << e;  // lists what is there
  Topics t;
  t.cloud = "/points";
  e = error_of<Error>([&] { r.read_all(t); });
  EXPECT_TRUE(has(e, "no topic '/points'")) << e;
  Topics w;
  w.imu = "/fix";
  e = error_of<Error>([&] { r.read_all(w); });
  EXPECT_TRUE(has(e, "topic '/fix' has type sensor_msgs/NavSatFix, not sensor_msgs/Imu")) << e;
}

TEST(BagErrors, OutOfOrderAndZeroStamps) {
  TempDir tmp;
  const auto p = tmp / "ooo.bag";
  {
    BagWriter w(p, Compression::None);
    prior::ImuSample s;
    s.accel = {0, 0, 9.81};
    for (const double t : {100.0, 100.01, 100.02, 100.015, 100.03}) {
      s.t = t;
      w.write_imu("/imu", s, "imu", 100.0 + 0.01 * static_cast<double>(w.messages()));  // record times in order
    }
    w.close();
  }
  BagReader r(p);
  Topics t;
  t.imu = "/imu";
  std::string e = error_of<Error>([&] { r.read_all(t); });
  EXPECT_TRUE(has(e, "/imu message 3") && has(e, "not after the previous one") && has(e, "100.015")) << e;
  ReadOptions drop;
  drop.out_of_order = OutOfOrder::Drop;
  std::map<std::string, TopicStats> st;
  const BagData d = r.read_all(t, drop, &st);
  EXPECT_EQ(d.imu.size(), 4u);
  EXPECT_EQ(st.at("/imu").dropped_out_of_order, 1);
  // Record times are in order: reading them instead of header stamps passes.
  ReadOptions rec;
  rec.stamps = StampSource::Record;
  EXPECT_EQ(r.read_all(t, rec).imu.size(), 5u);

  // A zero header stamp (driver left it unset).
  const auto z = tmp / "zero.bag";
  {
    rosbag::Bag bag(z.string(), rosbag::bagmode::Write);
    detail::Imu raw;  // header.stamp left at 0
    raw.header.frame_id = "imu";
    raw.linear_acceleration.z = 9.81;
    bag.write("/imu", detail::ros_time(100.0), raw);
    bag.close();
  }
  BagReader rz(z);
  e = error_of<Error>([&] { rz.read_all(t); });
  EXPECT_TRUE(has(e, "zero.bag: /imu message 0: header.stamp is zero") && has(e, "record times")) << e;
  EXPECT_EQ(rz.read_all(t, rec).imu.size(), 1u);
}

TEST(BagErrors, PointCloud2WithoutZ) {
  TempDir tmp;
  const auto p = tmp / "noz.bag";
  {
    rosbag::Bag bag(p.string(), rosbag::bagmode::Write);
    detail::PointCloud2 msg;
    msg.header.stamp = detail::ros_time(1000.0);
    msg.height = 1;
    msg.width = 2;
    for (const char* n : {"x", "y", "intensity"}) {
      detail::PointField f;
      f.name = n;
      f.offset = msg.point_step;
      f.datatype = 7;
      f.count = 1;
      msg.fields.push_back(f);
      msg.point_step += 4;
    }
    msg.row_step = msg.point_step * msg.width;
    msg.data.assign(msg.row_step, 0);
    bag.write("/points", msg.header.stamp, msg);
    bag.close();
  }
  BagReader r(p);
  Topics t;
  t.cloud = "/points";
  const std::string e = error_of<Error>([&] { r.read_all(t); });
  EXPECT_TRUE(has(e, "noz.bag: /points message 0") && has(e, "PointCloud2 without field z") &&
              has(e, "fields: x, y, intensity"))
      << e;
}

}  // namespace

namespace {

// Property: random damage to a small bag (every message type, each compression) gives a wiln::Error or reads
// — never a crash, a hang or a huge allocation. Seeded; the seed is printed on failure.
TEST(BagErrors, RandomDamageNeverCrashes) {
  WILN_SEEDED_RNG();
  TempDir tmp;
  int errors = 0, reads = 0;
  for (const Compression comp : {Compression::None, Compression::Lz4, Compression::Bz2}) {
    const auto good = tmp / "good.bag";
    {
      BagWriter w(good, comp);
      for (int k = 0; k < 20; ++k) {
        const double t = 50.0 + 0.1 * k;
        prior::ImuSample s;
        s.t = t;
        w.write_imu("/imu", s, "imu");
        OdometrySample o;
        o.t = t;
        w.write_odometry("/odom", o);
        FixSample f;
        f.t = t;
        w.write_fix("/fix", f);
        w.write_transforms("/tf", {{t, "a", "b", Isometry3::Identity(), false}}, t);
        PointCloud c(30);
        c.points().setRandom();
        c.stamp = t;
        w.write_cloud("/points", c);
      }
      w.close();
    }
    const std::string bytes = wiln::test::read_bytes(good);
    std::uniform_int_distribution<std::size_t> pos(13, bytes.size() - 1);
    std::uniform_int_distribution<int> len(1, 8), byte(0, 255);
    for (int i = 0; i < 150; ++i) {
      std::string bad = bytes;
      const std::size_t at = pos(rng);
      const int n = len(rng);
      for (int j = 0; j < n && at + j < bad.size(); ++j) bad[at + j] = static_cast<char>(byte(rng));
      const auto p = tmp / "bad.bag";
      wiln::test::write_bytes(p, bad);
      try {
        BagReader r(p);
        Topics t;
        t.imu = "/imu";
        t.odometry = "/odom";
        t.fix = "/fix";
        t.cloud = "/points";
        t.tf = {"/tf"};
        ReadOptions o;
        o.out_of_order = OutOfOrder::Drop;
        o.cloud.keep_invalid = true;
        r.read_all(t, o);
        ++reads;
      } catch (const Error& e) {
        ++errors;
        EXPECT_TRUE(std::string(e.what()).find("bad.bag") != std::string::npos) << e.what();
      }
    }
  }
  std::printf("random damage: %d errors, %d bags still readable (damage in payload values or padding)\n", errors,
              reads);
  EXPECT_GT(errors, 0);
}

}  // namespace

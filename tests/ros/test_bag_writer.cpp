// Writing bags: every message type written and read back (three compressions), atomic writes, and a real
// simulator run (wiln sim drive) converted to a bag and read back against its own files.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "ros_test_util.hpp"
#include "wiln/bag/reader.hpp"
#include "wiln/bag/sim_bag.hpp"
#include "wiln/bag/writer.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/core/io/tum.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/prior/sample_csv.hpp"
#include "wiln/sim/drive.hpp"
#include "wiln/sim/world.hpp"

namespace {

using namespace wiln;
using namespace wiln::bag;
using wiln::test::error_of;
using wiln::test::TempDir;

PointCloud sample_cloud(double stamp, int n) {
  PointCloud c(n);
  c.stamp = stamp;
  c.frame = "lidar";
  auto& in = c.add_descriptor(descriptor::kIntensity, 1);
  auto& ring = c.add_descriptor(descriptor::kRing, 1);
  auto& t = c.add_descriptor(descriptor::kTime, 1);
  for (int i = 0; i < n; ++i) {
    c.point(i) = Eigen::Vector3f(0.5f * i, -1.0f * i, 2.0f + 0.01f * i);
    in(0, i) = static_cast<float>(i % 7);
    ring(0, i) = static_cast<float>(i % 32);
    t(0, i) = 0.1f * static_cast<float>(i) / static_cast<float>(n);
  }
  return c;
}

class WriterRoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(WriterRoundTrip, EveryMessageType) {
  TempDir tmp;
  const auto p = tmp / "all.bag";
  const double t0 = 1700000000.0;
  {
    BagWriter w(p, GetParam());
    w.write_transforms("/tf_static", {{t0, "base_link", "lidar", from_xyz_rpy(0.1, 0, 0.5, 0, 0, 0.3), true}}, t0);
    for (int k = 0; k < 50; ++k) {
      prior::ImuSample s;
      s.t = t0 + 0.01 * k;
      s.gyro = {0.01 * k, -0.02, 0.03};
      s.accel = {0.1, 0.2, 9.81};
      w.write_imu("/imu/data", s, "imu");
      if (k % 10 == 0) {
        OdometrySample o;
        o.t = s.t;
        o.frame_id = "odom";
        o.child_frame_id = "base_link";
        o.pose = from_xyz_rpy(k, 2, 0, 0, 0, 0.01 * k);
        o.linear = {1.0, 0, 0};
        o.angular = {0, 0, 0.1};
        w.write_odometry("/odom", o);
        w.write_cloud("/points", sample_cloud(s.t, 1000 + k));
        FixSample f;
        f.t = s.t;
        f.latitude = 47.0 + 1e-6 * k;
        f.longitude = -71.0;
        f.altitude = 100;
        f.position_covariance[0] = 4;
        w.write_fix("/fix", f);
      }
    }
    EXPECT_FALSE(std::filesystem::exists(p));  // not before close()
    w.close();
  }
  ASSERT_TRUE(std::filesystem::exists(p));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(tmp.path()), {}), 1);  // no temporary left
  BagReader r(p);
  const BagInfo& info = r.info();
  EXPECT_EQ(info.find("/imu/data")->messages, 50);
  EXPECT_EQ(info.find("/points")->type, "sensor_msgs/PointCloud2");
  EXPECT_EQ(info.find("/odom")->md5sum, "cd5e73d190d741a2f92e81eda573aca7");  // the real nav_msgs/Odometry
  const std::string comp = GetParam() == Compression::Bz2 ? "bz2" : GetParam() == Compression::Lz4 ? "lz4" : "none";
  EXPECT_EQ(info.chunks.size(), 1u);
  EXPECT_GT(info.chunks.count(comp), 0u) << comp;
  Topics t;
  t.imu = "/imu/data";
  t.odometry = "/odom";
  t.cloud = "/points";
  t.fix = "/fix";
  t.tf = {"/tf_static"};
  const BagData d = r.read_all(t);
  ASSERT_EQ(d.imu.size(), 50u);
  EXPECT_NEAR(d.imu[49].t, t0 + 0.49, 1e-6);
  EXPECT_DOUBLE_EQ(d.imu[49].gyro.x(), 0.49);
  EXPECT_DOUBLE_EQ(d.imu[3].accel.z(), 9.81);
  ASSERT_EQ(d.odometry.size(), 5u);
  EXPECT_LT(pose_error(d.odometry[4].pose, from_xyz_rpy(40, 2, 0, 0, 0, 0.4)).translation, 1e-9);
  EXPECT_LT(pose_error(d.odometry[4].pose, from_xyz_rpy(40, 2, 0, 0, 0, 0.4)).rotation, 1e-9);
  EXPECT_EQ(d.odometry[0].child_frame_id, "base_link");
  ASSERT_EQ(d.clouds.size(), 5u);
  const PointCloud want = sample_cloud(t0 + 0.4, 1040);
  const PointCloud& got = d.clouds[4];
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(got.frame, "lidar");
  EXPECT_NEAR(got.stamp, want.stamp, 1e-6);
  // Point 0 is (0, 0, 2): kept. Every point, every descriptor, bit for bit (float32 fields, uint16 ring).
  EXPECT_EQ((got.points() - want.points()).cwiseAbs().maxCoeff(), 0.0f);
  for (const auto name : {descriptor::kIntensity, descriptor::kRing, descriptor::kTime})
    EXPECT_EQ((got.descriptor(name) - want.descriptor(name)).cwiseAbs().maxCoeff(), 0.0f) << name;
  ASSERT_EQ(d.fixes.size(), 5u);
  EXPECT_DOUBLE_EQ(d.fixes[4].latitude, 47.0 + 1e-6 * 40);
  EXPECT_DOUBLE_EQ(d.fixes[4].position_covariance[0], 4);
  ASSERT_EQ(d.transforms.size(), 1u);
  EXPECT_TRUE(d.transforms[0].is_static);
  EXPECT_EQ(d.transforms[0].child, "lidar");
  EXPECT_LT(pose_error(d.transforms[0].transform, from_xyz_rpy(0.1, 0, 0.5, 0, 0, 0.3)).translation, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Compressions, WriterRoundTrip,
                         ::testing::Values(Compression::None, Compression::Bz2, Compression::Lz4));

TEST(BagWriter, AtomicAndClearErrors) {
  TempDir tmp;
  const auto p = tmp / "x.bag";
  wiln::test::write_bytes(p, "old contents");
  {
    BagWriter w(p);
    prior::ImuSample s;
    s.t = 10;
    w.write_imu("/imu", s, "imu");
    // destroyed without close(): an interrupted writer leaves the old file and no temporary
  }
  EXPECT_EQ(wiln::test::read_bytes(p), "old contents");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(tmp.path()), {}), 1);
  {
    BagWriter w(p);
    prior::ImuSample s;
    s.t = 0;  // ROS time cannot be 0
    const std::string e = error_of<Error>([&] { w.write_imu("/imu", s, "imu"); });
    EXPECT_NE(e.find("outside ROS time"), std::string::npos) << e;
  }
  const std::string e = error_of<FileError>([&] { BagWriter w(tmp / "no/such/folder/x.bag"); });
  EXPECT_NE(e.find("x.bag: cannot create the bag"), std::string::npos) << e;
}

TEST(SimBag, GeodeticRoundTrip) {
  for (const Eigen::Vector3d& enu : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1234.5, -678.9, 12.3),
                                    Eigen::Vector3d(-20000, 15000, -300)}) {
    const Eigen::Vector3d g = geodetic_of(enu, 47.3215, -71.1473, 670);
    const Eigen::Vector3d back = enu_of(g.x(), g.y(), g.z(), 47.3215, -71.1473, 670);
    EXPECT_LT((back - enu).norm(), 1e-6) << enu.transpose();
  }
}

// A real 2 s simulator drive (a small world, as tests/sim does) → bag → read back against the run's own files.
TEST(SimBag, SimulatorRunRoundTrip) {
  TempDir tmp;
  sim::WorldConfig small;
  small.margin = 20;
  small.forest_band = 15;
  const sim::World world = sim::generate_world(small, 5);
  sim::DriveOptions o;
  o.path = "C";
  o.duration = 2.0;
  o.seed = 5;
  const auto run = tmp / "run";
  sim::run_drive(world, sim::SimConfig{}, o, run);
  SimBagOptions so;
  double last_fraction = 0;
  so.progress = [&](double f) { last_fraction = f; };
  const SimBagSummary s = write_sim_bag(run, tmp / "run.bag", so);
  EXPECT_DOUBLE_EQ(last_fraction, 1.0);
  EXPECT_EQ(s.clouds, 20);
  EXPECT_EQ(s.imu, 198);
  EXPECT_EQ(s.wheel_odom, 8);
  EXPECT_EQ(s.fixes, 10);
  EXPECT_EQ(s.ground_truth, 200);

  BagReader r(tmp / "run.bag");
  EXPECT_EQ(r.info().chunks.count("lz4"), 1u);
  Topics t;
  t.cloud = "/lidar/points";
  t.imu = "/imu/data";
  t.odometry = "/ground_truth/odom";
  t.fix = "/gnss/fix";
  t.tf = {"/tf_static"};
  const BagData d = r.read_all(t);  // strict stamps: monotonic on every topic
  Topics wt;
  wt.odometry = "/wheel_odom";
  const BagData wheel = r.read_all(wt);
  ASSERT_EQ(d.clouds.size(), 20u);
  ASSERT_EQ(d.imu.size(), 198u);
  ASSERT_EQ(d.odometry.size(), 200u);
  ASSERT_EQ(d.fixes.size(), 10u);
  ASSERT_EQ(wheel.odometry.size(), 8u);
  ASSERT_EQ(d.transforms.size(), 2u);

  // Sweep 3 against its PLY: same points, same per-point times (relative to the stamp), stamp + epoch.
  const PointCloud ply = io::read_cloud(run / "sweeps/000003.ply");
  const PointCloud& c = d.clouds[3];
  ASSERT_EQ(c.size(), ply.size());
  EXPECT_EQ((c.points() - ply.points()).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_EQ((c.descriptor(descriptor::kTime) - ply.descriptor(descriptor::kTime)).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_EQ((c.descriptor(descriptor::kRing) - ply.descriptor(descriptor::kRing)).cwiseAbs().maxCoeff(), 0.0f);
  // IMU and ground truth against their CSV / TUM files.
  const auto imu = prior::read_imu_csv(run / "imu.csv");
  for (std::size_t i = 0; i < imu.size(); ++i) {
    ASSERT_NEAR(d.imu[i].t - so.epoch, imu[i].t, 1e-6);
    ASSERT_LT((d.imu[i].gyro - imu[i].gyro).norm(), 1e-12);
    ASSERT_LT((d.imu[i].accel - imu[i].accel).norm(), 1e-12);
  }
  const auto truth = io::read_tum(run / "ground_truth.tum");
  for (std::size_t i = 0; i < truth.size(); ++i) {
    ASSERT_NEAR(d.odometry[i].t - so.epoch, truth[i].t, 1e-6);
    ASSERT_LT(pose_error(d.odometry[i].pose, truth[i].pose).translation, 1e-9);
  }
  // The ground-truth twist is the motion: forward speed ≈ the distance over the time.
  const double dist = (truth.back().pose.translation() - truth.front().pose.translation()).norm();
  double mean_v = 0;
  for (const auto& g : d.odometry) mean_v += g.linear.x() / static_cast<double>(d.odometry.size());
  EXPECT_NEAR(mean_v * (truth.back().t - truth.front().t), dist, 0.05 * dist + 0.01);
  // GNSS: back to local metres, equal to gnss.csv to the millimetre.
  std::ifstream g(run / "gnss.csv");
  std::string line;
  std::getline(g, line);
  for (std::size_t i = 0; std::getline(g, line); ++i) {
    double tt, x, y, z;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &tt, &x, &y, &z), 4);
    const Eigen::Vector3d enu = enu_of(d.fixes[i].latitude, d.fixes[i].longitude, d.fixes[i].altitude,
                                       so.origin_latitude, so.origin_longitude, so.origin_altitude);
    ASSERT_LT((enu - Eigen::Vector3d(x, y, z)).norm(), 1e-3) << i;
  }
  EXPECT_EQ(d.transforms[0].parent, "base_link");
}

}  // namespace

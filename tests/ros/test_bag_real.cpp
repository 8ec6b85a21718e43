// The real ROS 1 bags of robot_localization (../shared/data/robot_localization, see its README): message
// counts, monotonic stamps, and the wheel-odometry + IMU prior over test1 against its GPS track.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "test_support.hpp"
#include "wiln/bag/gnss.hpp"
#include "wiln/bag/reader.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/prior/offline.hpp"
#include "wiln/prior/prior_config.hpp"

namespace {

using namespace wiln;

wiln::bag::Topics topics(std::string imu, std::string odom, std::string fix = "") {
  wiln::bag::Topics t;
  t.imu = std::move(imu);
  t.odometry = std::move(odom);
  t.fix = std::move(fix);
  return t;
}
using namespace wiln::bag;

constexpr double kPi = 3.14159265358979323846;

TEST(BagReal, Test1InfoCountsAndCompression) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  const BagInfo info = bag_info(data_path_);
  EXPECT_EQ(info.version_major, 2);
  EXPECT_EQ(info.version_minor, 0);
  ASSERT_EQ(info.topics.size(), 3u);
  ASSERT_NE(info.find("/imu/data"), nullptr);
  EXPECT_EQ(info.find("/imu/data")->type, "sensor_msgs/Imu");
  EXPECT_EQ(info.find("/imu/data")->messages, 11865);
  EXPECT_EQ(info.find("/husky_velocity_controller/odom")->type, "nav_msgs/Odometry");
  EXPECT_EQ(info.find("/husky_velocity_controller/odom")->messages, 3952);
  EXPECT_EQ(info.find("/fix")->type, "sensor_msgs/NavSatFix");
  EXPECT_EQ(info.find("/fix")->messages, 989);
  EXPECT_EQ(info.messages, 11865 + 3952 + 989);
  EXPECT_NEAR(info.duration(), 395.3, 0.5);
  EXPECT_NEAR(info.find("/imu/data")->frequency(), 30, 1);
  EXPECT_NEAR(info.find("/husky_velocity_controller/odom")->frequency(), 10, 0.5);
  // The data README: bz2-compressed chunks.
  ASSERT_EQ(info.chunks.size(), 1u);
  EXPECT_GT(info.chunks.at("bz2"), 0);
  const std::string text = format_info(info);
  EXPECT_NE(text.find("/husky_velocity_controller/odom"), std::string::npos);
  EXPECT_NE(text.find("bz2"), std::string::npos);
}

TEST(BagReal, Test2InfoCounts) {
  WILN_REQUIRE_DATA("robot_localization/test2.bag");
  const BagInfo info = bag_info(data_path_);
  ASSERT_EQ(info.topics.size(), 2u);
  EXPECT_EQ(info.find("/imu/data")->messages, 3061);
  EXPECT_EQ(info.find("/jackal_velocity_controller/odom")->messages, 3060);
  EXPECT_NEAR(info.duration(), 61.2, 0.5);
  EXPECT_NEAR(info.find("/imu/data")->frequency(), 50, 1);
}

// Every stream read with the strict policy (an out-of-order or duplicated header stamp throws), and the
// samples checked again here: stamps strictly increasing, values finite and plausible.
void expect_monotonic(const std::filesystem::path& bag, const Topics& which, std::int64_t n_imu, std::int64_t n_odom,
                      std::int64_t n_fix) {
  BagReader reader(bag);
  std::int64_t calls = 0, last_done = -1, last_total = -1;
  ReadOptions opt;
  opt.progress = [&](std::int64_t done, std::int64_t total) {
    EXPECT_GE(done, last_done);
    last_done = done, last_total = total, ++calls;
  };
  std::map<std::string, TopicStats> stats;
  const BagData d = reader.read_all(which, opt, &stats);
  EXPECT_EQ(static_cast<std::int64_t>(d.imu.size()), n_imu);
  EXPECT_EQ(static_cast<std::int64_t>(d.odometry.size()), n_odom);
  EXPECT_EQ(static_cast<std::int64_t>(d.fixes.size()), n_fix);
  EXPECT_EQ(last_done, n_imu + n_odom + n_fix);
  EXPECT_EQ(last_total, n_imu + n_odom + n_fix);
  EXPECT_GE(calls, 100);
  for (std::size_t i = 1; i < d.imu.size(); ++i) ASSERT_GT(d.imu[i].t, d.imu[i - 1].t) << "imu " << i;
  for (std::size_t i = 1; i < d.odometry.size(); ++i) ASSERT_GT(d.odometry[i].t, d.odometry[i - 1].t) << "odom " << i;
  for (std::size_t i = 1; i < d.fixes.size(); ++i) ASSERT_GT(d.fixes[i].t, d.fixes[i - 1].t) << "fix " << i;
  double mean_g = 0;
  for (const auto& s : d.imu) {
    ASSERT_LT(s.accel.norm(), 40.0);  // bumps reach 15 m/s² on these robots
    ASSERT_LT(s.gyro.norm(), 5.0);
    mean_g += s.accel.norm() / static_cast<double>(d.imu.size());
  }
  EXPECT_NEAR(mean_g, 9.81, 0.3);
  for (const auto& o : d.odometry) {
    ASSERT_LT(std::abs(o.linear.x()), 3.0);
    ASSERT_EQ(o.child_frame_id, "base_link");
  }
}

TEST(BagReal, Test1StampsMonotonic) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  expect_monotonic(data_path_, topics("/imu/data", "/husky_velocity_controller/odom", "/fix"),
                   11865, 3952, 989);
}

TEST(BagReal, Test2StampsMonotonic) {
  WILN_REQUIRE_DATA("robot_localization/test2.bag");
  expect_monotonic(data_path_, topics("/imu/data", "/jackal_velocity_controller/odom"), 3061, 3060, 0);
}

// base_link → imu_link of test1. robot_localization's launch files publish it with
// `static_transform_publisher 0 -0.3 0.52 -1.570796327 0 1.570796327 base_link imu_link`, whose angles are
// yaw pitch roll: roll +π/2, pitch 0, yaw −π/2. (The data README reads them as roll pitch yaw; with that
// reading the robot starts upside down, see Test1ReadmeExtrinsicStartsUpsideDown.)
Isometry3 husky_imu() { return from_xyz_rpy(0, -0.3, 0.52, kPi / 2, 0, -kPi / 2); }

// The report's prior (§3.1): Madgwick attitude from the IMU, wheel-odometry speed rotated by it, integrated in
// 3-D, over test1's 395 s Husky drive, against the GPS track (NavSatFix → local ENU metres).
TrackComparison prior_vs_gps(const std::filesystem::path& bag, const Isometry3& robot_to_imu,
                             Eigen::Vector3d* initial_rpy = nullptr) {
  BagReader reader(bag);
  const BagData d = reader.read_all(topics("/imu/data", "/husky_velocity_controller/odom", "/fix"));
  // wiln's defaults (what `wiln bag prior` uses without --config), the extrinsic aside.
  prior::IntegratorOptions io = prior::read_prior_config(config::Section(YAML::Node(), "prior")).integrator;
  io.robot_to_imu = robot_to_imu;
  prior::WheelData wheels;
  for (const auto& o : d.odometry) wheels.body.push_back(to_body_velocity(o));
  prior::Warnings warnings([](const std::string&) {});
  const prior::PriorIntegrator integ = prior::run_prior(d.imu, wheels, io, &warnings);
  EXPECT_FALSE(integ.trajectory().empty());
  if (initial_rpy) *initial_rpy = rpy_of(integ.trajectory().poses().front().q.toRotationMatrix());
  const TrackComparison c = compare_with_gnss(integ.trajectory(), d.fixes);
  std::printf("test1 prior vs GPS: %d fixes over %.1f s; GPS track %.1f m, prior %.1f m\n"
              "  best-fit (yaw %.1f deg): rms %.2f m, max %.2f m, final %.2f m\n"
              "  start-aligned (first 20 m): rms %.2f m, max %.2f m, final %.2f m (%.1f %% of the track)\n"
              "  warnings: %s\n",
              c.matched, c.duration, c.gnss_length, c.prior_length, c.fit_yaw * 180 / kPi, c.fit.rms, c.fit.max,
              c.fit.final, c.start.rms, c.start.max, c.start.final, 100 * c.start.final / c.gnss_length,
              warnings.summary().empty() ? "none" : warnings.summary().c_str());
  return c;
}

// Measured (Debian 12, wiln's default prior options): best-fit rms 3.03 m, max 8.20 m; start-aligned final
// 10.7 m (2.7 % of the 395 m GPS track). The bounds leave ≈ 50 % margin over those numbers; what they measure
// is dominated by the GPS (a consumer receiver at 2.5 Hz, metre-level noise and multipath: its track is
// longer than the prior's mostly by its jitter) and by the prior's yaw drift (gyro only, no magnetometer).
TEST(BagReal, Test1PriorAgainstGps) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  Eigen::Vector3d rpy;
  const TrackComparison c = prior_vs_gps(data_path_, husky_imu(), &rpy);
  // The robot starts level (the Husky stands on the ground): the extrinsic maps the IMU's gravity to robot z.
  EXPECT_LT(std::abs(rpy.x()), 3 * kPi / 180) << rpy.transpose();
  EXPECT_LT(std::abs(rpy.y()), 3 * kPi / 180) << rpy.transpose();
  EXPECT_EQ(c.matched, 989);
  EXPECT_NEAR(c.gnss_length, 394, 20);
  EXPECT_NEAR(c.prior_length, c.gnss_length, 0.15 * c.gnss_length);
  EXPECT_LT(c.fit.rms, 4.5);
  EXPECT_LT(c.fit.max, 12.0);
  EXPECT_LT(c.start.final, 16.0);
  EXPECT_LT(c.start.rms, 15.0);
}

// The extrinsic as the data README spells it (rpy −π/2, 0, π/2) puts the IMU's gravity on robot −z: the robot
// starts upside down (roll ≈ 180°). The horizontal track is the same (a 180° roll leaves the forward axis
// alone and the attitude is integrated in 3-D), which is why only the start attitude tells them apart.
TEST(BagReal, Test1ReadmeExtrinsicStartsUpsideDown) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  Eigen::Vector3d rpy;
  const TrackComparison c = prior_vs_gps(data_path_, from_xyz_rpy(0, -0.3, 0.52, -kPi / 2, 0, kPi / 2), &rpy);
  EXPECT_GT(std::abs(rpy.x()), 170 * kPi / 180) << rpy.transpose();
  EXPECT_LT(c.fit.rms, 4.5);
}

// Against the wheel odometry alone (the controller's own integrated pose, yaw from the wheels). The
// horizontal comparison alone does not test the extrinsic: the prior integrates the attitude in 3-D and a wrong
// IMU yaw mount only rotates the whole track, which both alignments absorb (measured with an identity
// extrinsic: 3.11 m rms); the start attitude above does.
TEST(BagReal, Test1WheelOdometryAloneAgainstGps) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  BagReader reader(data_path_);
  const BagData d = reader.read_all(topics("", "/husky_velocity_controller/odom", "/fix"));
  prior::TrajectoryOptions to;
  to.max_gap = 0.5;  // 10 Hz
  prior::TrajectoryBuffer odom(to);
  for (const auto& o : d.odometry) odom.push(o.t, o.pose);
  const TrackComparison w = compare_with_gnss(odom, d.fixes);
  const TrackComparison p = prior_vs_gps(data_path_, husky_imu());
  std::printf("test1 wheel odometry alone vs GPS: best-fit rms %.2f m, max %.2f m; start-aligned final %.2f m\n",
              w.fit.rms, w.fit.max, w.start.final);
  // Measured: wheels alone 6.99 m rms, 17.5 m final (start-aligned); the IMU attitude halves the error.
  EXPECT_LT(p.fit.rms, 0.7 * w.fit.rms);
  EXPECT_LT(p.start.final, w.start.final);
}

}  // namespace

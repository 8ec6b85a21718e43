// CSV readers of the offline prior, and the prior's behaviour on bad input (issue 3: "Bad input: NaN
// samples, duplicated stamps, a 1-second IMU gap: a clear message, no crash, no NaN pose").
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <unistd.h>

#include "prior_sim.hpp"
#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/prior/offline.hpp"

using namespace wiln;
using namespace wiln::prior;

namespace {
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const FileError& e) {
    return e.what();
  }
  return "(no FileError)";
}
const char* kHeader = "time,wx,wy,wz,ax,ay,az\n";
}  // namespace

TEST(SampleCsv, BorealTcAndPlainLayouts) {
  const auto imu = parse_imu_csv(std::string(kHeader) + "0.0,0.1,0.2,0.3,1,2,9.8\n0.01,0,0,0,0,0,9.81\n", "imu.csv");
  ASSERT_EQ(imu.size(), 2u);
  EXPECT_DOUBLE_EQ(imu[0].gyro.z(), 0.3);
  EXPECT_DOUBLE_EQ(imu[0].accel.y(), 2.0);
  // Columns in another order, extra columns, CRLF line ends, no header.
  const auto re = parse_imu_csv("ax,ay,az,wx,wy,wz,temp,t\r\n1,2,3,4,5,6,20,0.5\r\n", "x.csv");
  EXPECT_DOUBLE_EQ(re[0].t, 0.5);
  EXPECT_DOUBLE_EQ(re[0].gyro.x(), 4.0);
  const auto plain = parse_imu_csv("0 ,1,2,3,4,5,6\n\n1,1,2,3,4,5,6\n", "plain.csv");
  EXPECT_EQ(plain.size(), 2u);
  const auto w = parse_wheels_csv("time,curL,curR,velL,velR\n0.0,0.86,0.59,0.19,0.21\n", "pro.csv");
  ASSERT_EQ(w.wheels.size(), 1u);
  EXPECT_DOUBLE_EQ(w.wheels[0].left, 0.19);
  EXPECT_DOUBLE_EQ(w.wheels[0].right, 0.21);
  const auto b = parse_wheels_csv("t,vx,vy,wz\n0,1.5,0.1,0.2\n", "twist.csv");
  ASSERT_EQ(b.body.size(), 1u);
  EXPECT_DOUBLE_EQ(b.body[0].linear.y(), 0.1);
  EXPECT_DOUBLE_EQ(b.body[0].yaw_rate, 0.2);
  EXPECT_EQ(parse_wheels_csv("0,1,2\n", "p.csv").wheels.size(), 1u);
}

TEST(SampleCsv, BadInputNamesFileAndLine) {
  const std::string h = kHeader;
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases = {
      {h + "0,0,0,0,0,0,9.8\n0.01,nan,0,0,0,0,9.8\n", "imu.csv: line 3: column 'wx': non-finite value 'nan'"},
      {h + "0,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,inf\n", "line 3: column 'az': non-finite"},
      {h + "0,0,0,0,0,0,9.8\n0,0,0,0,0,0,9.8\n", "line 3: time 0 s is a duplicate of the previous sample's"},
      {h + "0.02,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n", "line 3: time 0.01 s is before the previous sample's"},
      {h + "0,0,0,0,0,0,9.8\n0.01,0,0,0,0", "line 3: expected 7 columns, found 5 (truncated line?)"},
      {h + "0,0,0,0,0,0,9.8,1\n", "line 2: expected 7 columns, found 8"},
      {h + "0,0,0,0,abc,0,9.8\n", "line 2: column 'ax': 'abc' is not a number"},
      {"time,wx,wy,wz,ax,ay\n0,0,0,0,0,0\n", "line 1: IMU layout: no column named 'az'"},
      {h, "imu.csv: no data rows"},
      {"0,1,2\n", "plain IMU layout needs 7 columns"},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of([&] { parse_imu_csv(c.text, "imu.csv"); });
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "got: " << msg << "\nexpected: " << c.expect;
  }
  EXPECT_NE(error_of([] { parse_wheels_csv("time,velL,velR\n0,1,1\n0,1,1\n", "pro.csv"); }).find("pro.csv: line 3: time 0 s is a duplicate"),
            std::string::npos);
  EXPECT_NE(error_of([] { read_imu_csv("/nonexistent/imu.csv"); }).find("/nonexistent/imu.csv: cannot open"), std::string::npos);
}

TEST(SampleCsv, ReadsEveryBorealTcFile) {
  WILN_REQUIRE_DATA("borealtc");
  for (const auto& f : std::filesystem::recursive_directory_iterator(data_path_)) {
    if (f.path().extension() != ".csv") continue;
    const std::string name = f.path().filename().string();
    if (name.rfind("imu_", 0) == 0) {
      const auto imu = read_imu_csv(f.path());
      EXPECT_GT(imu.size(), 1000u) << f.path();
      EXPECT_NEAR(imu[1].t - imu[0].t, 0.01, 1e-9) << f.path();  // 100 Hz
      EXPECT_NEAR(imu[0].accel.norm(), 9.8, 4.0) << f.path();    // m/s², not g
    } else if (name.rfind("pro_", 0) == 0) {
      const auto w = read_wheels_csv(f.path());
      EXPECT_GT(w.wheels.size(), 100u) << f.path();
      EXPECT_NEAR(w.wheels[1].t - w.wheels[0].t, 1.0 / 6.5, 1e-6) << f.path();
    }
  }
}

TEST(PriorBadInput, NanSamplesDuplicatesAndAOneSecondGap) {
  std::vector<std::string> printed;
  Warnings w([&](const std::string& m) { printed.push_back(m); });
  sim::Motion m;
  m.v = {1.0, 0, 0};
  m.w = {0, 0, 0.5};
  PriorIntegrator integ({}, &w);
  integ.add_wheels(m.wheels(0.0, 1.0));
  for (int k = 0; k <= 300; ++k) {
    const double t = k * 0.01;
    if (t > 1.0 && t < 2.0) continue;  // 1-second IMU dropout
    if (k % 10 == 0) integ.add_wheels(m.wheels(t, 1.0));
    ImuSample s = m.imu(t);
    integ.add_imu(s);
    if (k == 50) {
      s.gyro.y() = std::nan("");
      integ.add_imu(s);  // NaN sample (after its valid twin: also a duplicate stamp if it were finite)
      integ.add_imu(m.imu(t));  // duplicated stamp
    }
  }
  const auto& traj = integ.trajectory();
  for (const auto& p : traj.poses()) ASSERT_TRUE(p.p.allFinite() && p.q.coeffs().allFinite());
  EXPECT_EQ(integ.filter().stats().rejected_non_finite, 1);
  EXPECT_EQ(integ.filter().stats().rejected_out_of_order, 1);
  EXPECT_EQ(integ.filter().stats().gaps, 1);
  EXPECT_EQ(traj.size(), 301u - 99u);
  bool gap_msg = false;
  for (const auto& s : printed) gap_msg = gap_msg || s.find("IMU gap of 1.000 s ending at t=2.000000 s") != std::string::npos;
  EXPECT_TRUE(gap_msg);
  // The pose across the gap: constant twist, so the attitude is still exact, and the position follows the
  // arc through the gap in max_dt pieces (one straight 1 s chord of this 0.5 rad turn would be 1 cm off).
  const PoseError after = pose_error(traj.at(3.0), m.pose(3.0));
  std::cout << "[ measured ] after a 1 s IMU gap while turning: " << after.translation << " m, " << after.rotation << " rad\n";
  EXPECT_LT(after.rotation, 1e-9);
  EXPECT_LT(after.translation, 1e-4);
  // Inside the gap the buffer refuses to guess.
  try {
    traj.at(1.5);
    FAIL() << "expected an error inside the gap";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("gap of the prior"), std::string::npos) << e.what();
  }
}

TEST(PriorBadInput, WriteTumAndReadItBack) {
  sim::Motion m;
  m.v = {1.0, 0, 0};
  m.w = {0, 0, 1.0};
  WheelData w;
  for (int k = 0; k <= 10; ++k) w.wheels.push_back(m.wheels(k * 0.1, 1.0));
  const PriorIntegrator integ = run_prior(m.imu_stream(1.0), w, {});
  const auto path = std::filesystem::temp_directory_path() / ("wiln_prior_test_" + std::to_string(::getpid()) + ".tum");
  write_tum(path, integ.trajectory());
  std::ifstream in(path);
  std::string line;
  int n = 0;
  double t, x, y, z, qx, qy, qz, qw;
  while (in >> t >> x >> y >> z >> qx >> qy >> qz >> qw) {
    const Isometry3 T = Eigen::Translation3d(x, y, z) * Eigen::Quaterniond(qw, qx, qy, qz);
    const PoseError e = pose_error(T, integ.trajectory().at(t));  // 9 decimals written
    EXPECT_LT(e.translation, 1e-8);
    EXPECT_LT(e.rotation, 1e-8);
    ++n;
  }
  EXPECT_EQ(n, 101);
  std::filesystem::remove(path);
}

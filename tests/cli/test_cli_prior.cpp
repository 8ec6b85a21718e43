// `wiln prior` end to end on a real BorealTC run: one TUM line per IMU sample, and clear errors.
#include <gtest/gtest.h>

#include "cli_run.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "test_support.hpp"

namespace {
using Out = wiln::test::CliOutput;
using wiln::test::has;
Out wiln_run(const std::string& args) { return wiln::test::run_cli(WILN_BINARY, args); }
}  // namespace

TEST(CliPrior, BorealTcSnowRunToTum) {
  WILN_REQUIRE_DATA("borealtc/SNOW/imu_00.csv");
  const auto d = wiln::test::data_dir() / "borealtc" / "SNOW";
  const auto out = std::filesystem::temp_directory_path() / ("wiln_prior_" + std::to_string(::getpid()) + ".tum");
  const Out r = wiln_run("prior --quiet --imu " + (d / "imu_00.csv").string() + " --wheels " + (d / "pro_00.csv").string() +
                         " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.text;
  std::ifstream imu(d / "imu_00.csv"), tum(out);
  std::string line;
  int imu_lines = -1, tum_lines = 0;  // the IMU file has a header
  while (std::getline(imu, line)) ++imu_lines;
  double prev_t = -1;
  while (std::getline(tum, line)) {
    std::istringstream is(line);
    double t, x, y, z, qx, qy, qz, qw;
    ASSERT_TRUE(is >> t >> x >> y >> z >> qx >> qy >> qz >> qw) << line;
    EXPECT_GT(t, prev_t);
    prev_t = t;
    EXPECT_NEAR(qx * qx + qy * qy + qz * qz + qw * qw, 1.0, 1e-6);
    EXPECT_TRUE(std::isfinite(x) && std::isfinite(y) && std::isfinite(z));
    ++tum_lines;
  }
  EXPECT_EQ(tum_lines, imu_lines);
  std::filesystem::remove(out);
}

TEST(CliPrior, BadInputsAreOneLineErrors) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto imu = dir / ("wiln_prior_imu_" + std::to_string(::getpid()) + ".csv");
  const auto wheels = dir / ("wiln_prior_wheels_" + std::to_string(::getpid()) + ".csv");
  const auto cfg = dir / ("wiln_prior_cfg_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(imu) << "time,wx,wy,wz,ax,ay,az\n0.0,0,0,0,0,0,9.81\n0.01,0,0,nan,0,0,9.81\n0.02,0,0\n";
  std::ofstream(wheels) << "t,v_left,v_right\n0.0,0,0\n";
  std::ofstream(cfg) << "prior:\n  madgwick: {gian: 0.1}\n";
  const Out bad_csv = wiln_run("prior --imu " + imu.string() + " --wheels " + wheels.string() + " --out /dev/null");
  EXPECT_EQ(bad_csv.status, 2) << bad_csv.text;
  EXPECT_NE(bad_csv.text.find(imu.filename().string()), std::string::npos) << bad_csv.text;
  const Out bad_cfg = wiln_run("prior --imu " + imu.string() + " --wheels " + wheels.string() + " --out /dev/null --config " +
                               cfg.string());
  EXPECT_EQ(bad_cfg.status, 2) << bad_cfg.text;
  EXPECT_NE(bad_cfg.text.find("gian"), std::string::npos) << bad_cfg.text;
  for (const auto& p : {imu, wheels, cfg}) std::filesystem::remove(p);
}

// End-to-end tests of `wiln bag info|prior|from-sim` (exit codes, messages, JSON) on the real bags.
#include <gtest/gtest.h>

#include "cli_run.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "test_support.hpp"

namespace {

using Out = wiln::test::CliOutput;
using wiln::test::has;
Out wiln_run(const std::string& args) { return wiln::test::run_cli(WILN_BINARY, args); }

TEST(CliBag, InfoLikeRosbagInfo) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  const Out r = wiln_run("bag info " + data_path_.string());
  ASSERT_EQ(r.status, 0) << r.text;
  EXPECT_TRUE(has(r, "duration:    395.3 s")) << r.text;
  EXPECT_TRUE(has(r, "messages:    16806")) << r.text;
  EXPECT_TRUE(has(r, "compression: bz2 [10/10 chunks]")) << r.text;
  EXPECT_TRUE(has(r, "/imu/data                          11865 msgs    30.01 Hz  sensor_msgs/Imu")) << r.text;
  const Out j = wiln_run("bag info --json " + data_path_.string());
  ASSERT_EQ(j.status, 0) << j.text;
  EXPECT_TRUE(has(j, "\"messages\": 16806")) << j.text;
  EXPECT_TRUE(has(j, "{\"name\": \"/fix\", \"type\": \"sensor_msgs/NavSatFix\", \"messages\": 989")) << j.text;
}

TEST(CliBag, ClearErrors) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  Out r = wiln_run("bag info /nonexistent/x.bag");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(has(r, "wiln: error: /nonexistent/x.bag: no such file")) << r.text;
  r = wiln_run("bag prior --quiet " + data_path_.string() + " --odom /odom");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(has(r, "no topic '/odom' in the bag; topics: /fix (sensor_msgs/NavSatFix)")) << r.text;
  r = wiln_run("bag prior --quiet " + data_path_.string() + " --odom /fix");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(has(r, "topic '/fix' has type sensor_msgs/NavSatFix, not nav_msgs/Odometry")) << r.text;
}

TEST(CliBag, PriorAgainstGps) {
  WILN_REQUIRE_DATA("robot_localization/test1.bag");
  const auto out = std::filesystem::temp_directory_path() / ("wiln_bag_prior_" + std::to_string(::getpid()) + ".tum");
  const Out r = wiln_run("bag prior " + data_path_.string() +
                         " --odom /husky_velocity_controller/odom --fix /fix --robot-to-imu \"0 -0.3 0.52 1.5707963 0 "
                         "-1.5707963\" --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.text;
  EXPECT_TRUE(has(r, "prior: 11865 poses")) << r.text;
  EXPECT_TRUE(has(r, "best-fit alignment")) << r.text;
  std::ifstream tum(out);
  int lines = 0;
  for (std::string l; std::getline(tum, l);) ++lines;
  EXPECT_EQ(lines, 11865);
  std::filesystem::remove(out);
}

}  // namespace

// `wiln teach --recording|--bag` and `wiln localize --recording|--bag` end to end (issues 6 and 7): a short
// simulated drive recorded to disk taught into a map, a second drive localized against it, the same drive as a
// ROS 1 bag giving the same answer, and bad input refused with a message naming it.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <regex>
#include <string>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using wiln::test::has;

namespace {

wiln::test::CliOutput wiln_run(const std::string& args) { return wiln::test::run_cli(WILN_BINARY, args); }

// One world, a 6 s teach drive and a 6 s repeat drive of path C (2 s at rest each), the teach replayed into a map.
struct Runs {
  fs::path dir;
  wiln::test::CliOutput teach;
  Runs() {
    dir = fs::temp_directory_path() / ("wiln_cli_replay_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string d = dir.string();
    auto ok = [](const wiln::test::CliOutput& o) {
      if (o.status != 0) throw std::runtime_error(o.text);
    };
    ok(wiln_run("sim world --seed 3 --out " + d + "/w"));
    ok(wiln_run("sim drive --world " + d + "/w --path C --duration 6 --seed 1 --out " + d + "/teach_rec"));
#ifdef WILN_HAVE_ROS_BAG
    // The simulator writes the repeat drive as a run folder and, directly, as a ROS 1 bag.
    ok(wiln_run("sim drive --world " + d + "/w --path C --duration 6 --seed 5 --out " + d + "/repeat_rec --bag " + d +
                "/repeat.bag"));
#else
    ok(wiln_run("sim drive --world " + d + "/w --path C --duration 6 --seed 5 --out " + d + "/repeat_rec"));
#endif
    teach = wiln_run("teach --recording " + d + "/teach_rec --db " + d + "/maps.db --out " + d + "/teach_run");
  }
  ~Runs() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string p(const std::string& name) const { return (dir / name).string(); }
};

Runs& runs() {
  static Runs r;
  return r;
}

double summary_value(const fs::path& summary, const std::string& key) {
  return YAML::LoadFile(summary.string())[key].as<double>();
}

}  // namespace

TEST(CliReplay, TeachFromARecordingStoresTheMapThePathAndItsTruth) {
  auto& r = runs();
  ASSERT_EQ(r.teach.status, 0) << r.teach.text;
  EXPECT_TRUE(has(r.teach, "teach 'C': completed")) << r.teach.text;
  const auto info = wiln_run("map info " + r.p("maps.db"));
  EXPECT_TRUE(has(info, "trajectory 'path':")) << info.text;
  EXPECT_TRUE(has(info, "trajectory 'path.truth':")) << info.text;
  // The stored truth is the recorded ground truth at the path's instants: same pose count, same length.
  std::smatch p, t;
  ASSERT_TRUE(std::regex_search(info.text, p, std::regex("'path': ([0-9]+) poses, ([0-9.]+) m"))) << info.text;
  ASSERT_TRUE(std::regex_search(info.text, t, std::regex("'path.truth': ([0-9]+) poses, ([0-9.]+) m"))) << info.text;
  EXPECT_EQ(p[1].str(), t[1].str());
  EXPECT_GT(std::stod(p[2].str()), 3.0);
  EXPECT_NEAR(std::stod(p[2].str()), std::stod(t[2].str()), 0.02 * std::stod(t[2].str()) + 0.1);
  // The teach's own localization against the recorded ground truth.
  EXPECT_LT(summary_value(r.dir / "teach_run" / "summary.json", "localization_error_max_m"), 0.10);
  EXPECT_EQ(wiln_run("map check " + r.p("maps.db")).status, 0);
}

TEST(CliReplay, LocalizeARecordedDriveAgainstTheMap) {
  auto& r = runs();
  ASSERT_EQ(r.teach.status, 0) << r.teach.text;
  const auto o = wiln_run("localize --recording " + r.p("repeat_rec") + " --db " + r.p("maps.db") +
                          " --name C --quiet --out " + r.p("loc_rec"));
  ASSERT_EQ(o.status, 0) << o.text;
  const auto s = r.dir / "loc_rec" / "summary.json";
  EXPECT_LT(summary_value(s, "localization_error_median_m"), 0.05);
  EXPECT_LT(summary_value(s, "cross_track_max_m"), 0.5);
  EXPECT_EQ(YAML::LoadFile(s.string())["interventions"].size(), 0u);
  // `repeat --recording` is the same offline localization, and says so.
  const auto rep = wiln_run("repeat --recording " + r.p("repeat_rec") + " --db " + r.p("maps.db") + " --name C");
  EXPECT_EQ(rep.status, 0) << rep.text;
  EXPECT_TRUE(has(rep, "offline localization")) << rep.text;
}

#ifdef WILN_HAVE_ROS_BAG
TEST(CliReplay, ABagOfTheDriveGivesTheSameLocalization) {
  auto& r = runs();
  ASSERT_EQ(r.teach.status, 0) << r.teach.text;
  ASSERT_TRUE(fs::exists(r.dir / "repeat.bag"));  // written by `wiln sim drive --bag`
  const auto info = wiln_run("bag info " + r.p("repeat.bag"));
  EXPECT_TRUE(has(info, "/ground_truth/odom")) << info.text;
  const auto o = wiln_run("localize --bag " + r.p("repeat.bag") + " --db " + r.p("maps.db") + " --name C --out " +
                          r.p("loc_bag"));
  ASSERT_EQ(o.status, 0) << o.text;
  EXPECT_TRUE(has(o, "lidar extrinsic base_link → lidar from /tf_static")) << o.text;
  EXPECT_TRUE(has(o, "ground truth from /ground_truth/odom")) << o.text;
  const auto rec = wiln_run("localize --recording " + r.p("repeat_rec") + " --db " + r.p("maps.db") +
                            " --name C --quiet --out " + r.p("loc_rec2"));
  ASSERT_EQ(rec.status, 0) << rec.text;
  // The same drive through the bag (twist odometry, header stamps, tf_static extrinsics) and through the folder
  // (track speeds): the two prior inputs differ, so the results agree closely, not bit for bit.
  for (const char* key : {"localization_error_median_m", "cross_track_median_m"})
    EXPECT_NEAR(summary_value(r.dir / "loc_bag" / "summary.json", key),
                summary_value(r.dir / "loc_rec2" / "summary.json", key), 0.01)
        << key;
  // A map taught from a bag converted afterwards (`wiln bag from-sim`).
  ASSERT_EQ(wiln_run("bag from-sim " + r.p("teach_rec") + " --out " + r.p("teach.bag") + " --quiet").status, 0);
  const auto t = wiln_run("teach --bag " + r.p("teach.bag") + " --db " + r.p("bag_maps.db") + " --name C-bag --quiet");
  EXPECT_EQ(t.status, 0) << t.text;
  EXPECT_TRUE(has(wiln_run("map info " + r.p("bag_maps.db")), "trajectory 'path.truth'"));
}

TEST(CliReplay, BagProblemsAreNamed) {
  auto& r = runs();
  const std::string bag = " --bag " + r.p("repeat.bag") + " --db " + r.p("maps.db");
  auto o = wiln_run("localize" + bag + " --name C --points /velodyne_points");
  EXPECT_NE(o.status, 0);
  EXPECT_TRUE(has(o, "/velodyne_points")) << o.text;
  o = wiln_run("localize" + bag + " --name C --imu /lidar/points");  // a topic of another type
  EXPECT_NE(o.status, 0);
  EXPECT_TRUE(has(o, "/lidar/points")) << o.text;
  o = wiln_run("teach --bag " + r.p("repeat.bag") + " --db " + r.p("x.db"));  // no --name
  EXPECT_NE(o.status, 0);
  EXPECT_TRUE(has(o, "--name")) << o.text;
  o = wiln_run("localize" + bag + " --name no-such-map");
  EXPECT_NE(o.status, 0);
  EXPECT_TRUE(has(o, "no-such-map")) << o.text;
}
#endif

TEST(CliReplay, RecordingProblemsAreNamed) {
  auto& r = runs();
  // Not a recording.
  auto o = wiln_run("localize --recording " + r.p("w") + " --db " + r.p("maps.db") + " --name C");
  EXPECT_NE(o.status, 0);
  EXPECT_TRUE(has(o, "no manifest.yaml")) << o.text;
  // A recording without sweeps.
  ASSERT_EQ(wiln_run("sim drive --world " + r.p("w") + " --path C --duration 3 --no-sweeps --out " + r.p("nosweeps")).status, 0);
  o = wiln_run("teach --recording " + r.p("nosweeps") + " --db " + r.p("y.db"));
  EXPECT_NE(o.status, 0);
  EXPECT_TRUE(has(o, "no lidar sweeps")) << o.text;
  // A truncated IMU file.
  fs::copy(r.dir / "repeat_rec", r.dir / "truncated", fs::copy_options::recursive);
  const auto imu = r.dir / "truncated" / "imu.csv";
  fs::resize_file(imu, fs::file_size(imu) / 2 + 3);
  o = wiln_run("localize --recording " + r.p("truncated") + " --db " + r.p("maps.db") + " --name C");
  EXPECT_NE(o.status, 0);
  EXPECT_TRUE(has(o, "imu.csv")) << o.text;
  // --world and --recording together.
  o = wiln_run("teach --world " + r.p("w") + " --recording " + r.p("repeat_rec") + " --db " + r.p("z.db"));
  EXPECT_NE(o.status, 0);
}

// The simulated-world phases on the command line: the path taught from the recording repeated closed loop in
// the same world (the robot steered by the controller), and a short teach driven in the world itself.
TEST(CliReplay, TeachAndRepeatInAWorldWriteTheirSummaries) {
  auto& r = runs();
  ASSERT_EQ(r.teach.status, 0) << r.teach.text;
  const auto rep = wiln_run("repeat --world " + r.p("w") + " --db " + r.p("maps.db") + " --name C --quiet --out " +
                            r.p("repeat_world"));
  ASSERT_EQ(rep.status, 0) << rep.text;
  const YAML::Node s = YAML::LoadFile((r.dir / "repeat_world" / "summary.json").string());
  for (const char* k : {"distance_m", "completed", "interventions", "collisions", "cross_track_median_m",
                        "cross_track_max_m", "localization_error_median_m", "localization_error_max_m",
                        "processing_ms_median", "processing_ms_p99"})
    EXPECT_TRUE(s[k].IsDefined()) << k;
  EXPECT_TRUE(s["completed"].as<bool>());
  EXPECT_EQ(s["interventions"].size(), 0u);
  EXPECT_EQ(s["collisions"].as<int>(), 0);
  EXPECT_GT(s["distance_m"].as<double>(), 3.0);
  EXPECT_LT(s["cross_track_max_m"].as<double>(), 0.3);
  EXPECT_LT(s["localization_error_max_m"].as<double>(), 0.15);
  EXPECT_TRUE(fs::exists(r.dir / "repeat_world" / "sweeps.csv"));

  const auto teach = wiln_run("teach --world " + r.p("w") + " --path C --duration 3 --name C3 --quiet --db " +
                              r.p("world.db") + " --out " + r.p("teach_world"));
  ASSERT_EQ(teach.status, 0) << teach.text;
  EXPECT_TRUE(has(wiln_run("map info " + r.p("world.db")), "C3")) ;
  EXPECT_LT(summary_value(r.dir / "teach_world" / "summary.json", "localization_error_max_m"), 0.10);
  // The name is taken now: a second teach under it is refused unless --replace.
  const auto again = wiln_run("teach --world " + r.p("w") + " --path C --duration 1 --name C3 --quiet --db " +
                              r.p("world.db"));
  EXPECT_NE(again.status, 0);
  EXPECT_TRUE(has(again, "C3")) << again.text;

  // A replacement that fails half-way (a sweep file of the recording cut short) leaves the old map as it was;
  // what it taught stays under the staging name, marked incomplete.
  const auto info_of = [&](const std::string& name) {
    const auto o = wiln_run("map info " + r.p("world.db") + " \"" + name + "\"");
    std::smatch m;
    EXPECT_TRUE(std::regex_search(o.text, m, std::regex("points +([0-9][0-9 ]*)"))) << o.text;
    return std::make_pair(m.size() > 1 ? m[1].str() : std::string(), o.text);
  };
  const auto before = info_of("C3");
  fs::copy(r.dir / "teach_rec", r.dir / "broken_rec", fs::copy_options::recursive);
  const auto victim = r.dir / "broken_rec" / "sweeps" / "000035.ply";
  fs::resize_file(victim, fs::file_size(victim) / 2);
  const auto broken = wiln_run("teach --recording " + r.p("broken_rec") + " --name C3 --replace --quiet --db " +
                               r.p("world.db"));
  EXPECT_NE(broken.status, 0);
  EXPECT_TRUE(has(broken, "000035.ply")) << broken.text;
  const auto after = info_of("C3");
  EXPECT_EQ(after.first, before.first);
  EXPECT_TRUE(has({0, after.second}, "complete = true")) << after.second;
  const auto staged = info_of("C3 (replacement in progress)");
  EXPECT_TRUE(has({0, staged.second}, "complete = false")) << staged.second;
  EXPECT_EQ(wiln_run("map check " + r.p("world.db")).status, 0);
  // A replacement that finishes takes the old map's place, and the staging map is gone.
  const auto replaced = wiln_run("teach --world " + r.p("w") + " --path C --duration 3 --seed 9 --name C3 --replace --quiet --db " +
                                 r.p("world.db"));
  ASSERT_EQ(replaced.status, 0) << replaced.text;
  const auto list = wiln_run("map info " + r.p("world.db"));
  EXPECT_TRUE(has(list, "C3")) << list.text;
  EXPECT_FALSE(has(list, "replacement in progress")) << list.text;
  EXPECT_NE(info_of("C3").first, before.first);  // another sensor-noise seed: other points
}

// Ctrl-C during a teach (the normal way an operator ends one early): the teach stops at its next progress
// report, says so, and keeps every cell and the path committed so far, with the map marked incomplete.
TEST(CliReplay, CtrlCDuringATeachKeepsWhatWasTaught) {
  auto& r = runs();
  const std::string db = r.p("sigint.db"), log = r.p("sigint.log"), world = r.p("w");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    execl(WILN_BINARY, "wiln", "teach", "--world", world.c_str(), "--path", "C", "--duration", "120", "--quiet",
          "--db", db.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Until the teach has mapped for a while: its database exists, then 12 s more (≈ 3 simulated seconds).
  for (int i = 0; i < 600 && !fs::exists(db); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::this_thread::sleep_for(std::chrono::seconds(12));
  ASSERT_EQ(kill(pid, SIGINT), 0);
  int st = 0;
  ASSERT_EQ(waitpid(pid, &st, 0), pid);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_TRUE(WIFEXITED(st)) << "killed by the signal instead of stopping: " << text;
  EXPECT_EQ(WEXITSTATUS(st), 2) << text;
  EXPECT_NE(text.find("teach interrupted by SIGINT"), std::string::npos) << text;
  EXPECT_EQ(wiln_run("map check " + db).status, 0);
  const auto info = wiln_run("map info " + db + " C");
  EXPECT_TRUE(has(info, "complete = false")) << info.text;
  EXPECT_TRUE(has(info, "interrupted_after_sweeps = ")) << info.text;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(info.text, m, std::regex("points +([0-9][0-9 ]*)"))) << info.text;
  std::string digits = m[1].str();
  digits.erase(std::remove(digits.begin(), digits.end(), ' '), digits.end());
  EXPECT_GE(std::stoll(digits), 10000) << info.text;  // the sweeps mapped before the signal were kept
}

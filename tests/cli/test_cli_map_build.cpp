// `wiln map build` end to end: scans of a known scene matched to poses by the time in their names (poses at
// another rate, interpolated) or in natural name order; --register correcting drifting poses; every bad input refused
// with a message naming it; norlab_icp_mapper's real scans.
#include <gtest/gtest.h>

#include "cli_run.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../mapping/synthetic_scans.hpp"
#include "../store/store_fixtures.hpp"
#include "test_support.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/core/io/tum.hpp"
#include "wiln/core/statistics.hpp"
#include "wiln/store/global_map.hpp"
#include "wiln/store/map_database.hpp"

using namespace wiln;

namespace {

using Out = wiln::test::CliOutput;
using wiln::test::has;
Out wiln_run(const std::string& args) { return wiln::test::run_cli(WILN_BINARY, args); }

constexpr std::int64_t kSec = 1690000000;

// Sensor 1 m above the ground driving +x through the yard at 5 m/s equivalent (0.5 m per 0.1 s scan), turning
// slowly: the truth at time t since kSec.
Isometry3 truth_at(double t) { return test::pose_xyz_yaw(-5.0 + 5.0 * t, 0.3 * t, 1.0, 0.05 * t); }

std::string tum_line(double t, const Isometry3& T) {
  const Eigen::Quaterniond q(T.rotation());
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", t, T.translation().x(),
                T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w());
  return buf;
}

struct Drive {
  store::fixtures::TempDir dir;
  std::filesystem::path scans = dir / "scans", poses = dir / "poses.tum", db = dir / "maps.wiln";
  std::vector<double> times;  // since kSec
  // n scans at 10 Hz starting at 0.05 s (so the first nsec field, 50000000, has 8 digits and sorts after
  // 150000000 as text); poses at 20 Hz covering them; `drift` m/s of odometry drift in x and y.
  Drive(int n, double drift, bool stamped_names = true) {
    std::filesystem::create_directories(scans);
    std::mt19937_64 rng(7);
    const test::Scene scene = test::yard_scene();
    for (int i = 0; i < n; ++i) {
      const double t = 0.05 + 0.1 * i;
      times.push_back(t);
      const PointCloud c = test::scan_scene(scene, truth_at(t), rng);
      const std::int64_t nsec = std::llround(t * 1e9);
      const std::string name = stamped_names ? "cloud_" + std::to_string(kSec) + "_" + std::to_string(nsec) + ".ply"
                                             : "scan_" + std::to_string(i + 1) + ".ply";  // (natural order)
      io::write_cloud(scans / name, c);
    }
    std::string tum;
    if (stamped_names) {
      for (double t = 0.0; t <= 0.1 * n + 0.05; t += 0.05) {
        Isometry3 T = truth_at(t);
        T.translation() += Eigen::Vector3d(drift * t, drift * t, 0);
        tum += tum_line(static_cast<double>(kSec) + t, T);
      }
    } else {
      for (const double t : times) tum += tum_line(static_cast<double>(kSec) + t, truth_at(t));
    }
    io::write_text_atomic(poses, tum);
  }
  std::string args(const std::string& extra = "") const {
    return "map build --scans " + scans.string() + " --poses " + poses.string() + " --db " + db.string() +
           " --name yard --quiet " + extra;
  }
};

// Median distance of the map's points near the +x wall's inner face (x = 20) from that face, and of ground
// points from z = 0: sharp (≈ the 2 cm range noise) only when every scan was placed at its true pose.
struct Sharpness {
  double wall = 0, ground = 0;
  double wall_spread = 0;  // median |x − median x|: independent of where the first scan put the map
  std::size_t wall_points = 0;
};
Sharpness sharpness(const std::filesystem::path& db_file) {
  store::MapDatabase db(db_file, store::MapDatabase::Access::ReadOnly);
  const PointCloud map = store::load_global_map(db, "yard");
  std::vector<double> wall, ground, wall_x;
  for (Eigen::Index i = 0; i < map.points().cols(); ++i) {
    const Eigen::Vector3f p = map.points().col(i);
    if (p.x() > 19.0 && p.x() < 20.6 && std::abs(p.y()) < 15 && p.z() > 0.3) {
      wall.push_back(std::abs(p.x() - 20.0));
      wall_x.push_back(p.x());
    }
    if (std::abs(p.z()) < 0.5 && std::hypot(p.x(), p.y()) < 15) ground.push_back(std::abs(p.z()));
  }
  Sharpness s;
  s.wall = stats::median(wall);
  s.ground = stats::median(ground);
  s.wall_points = wall.size();
  const double mx = stats::median(wall_x);
  for (double& x : wall_x) x = std::abs(x - mx);
  s.wall_spread = stats::median(wall_x);
  return s;
}

}  // namespace

TEST(CliMapBuild, MatchesScansToInterpolatedPosesByTheTimeInTheirNames) {
  const Drive d(8, 0.0);
  const Out o = wiln_run(d.args());
  ASSERT_EQ(o.status, 0) << o.text;
  EXPECT_TRUE(has(o, "8 scans (matched by time)")) << o.text;
  // The stored trajectory is the truth at each scan's time (interpolated between 20 Hz poses; the scans sit
  // half-way between two of them), in time order although the names do not sort that way as text.
  store::MapDatabase db(d.db, store::MapDatabase::Access::ReadOnly);
  const ReferenceTrajectory tr = db.read_trajectory("yard", "scans");
  ASSERT_EQ(tr.size(), 8u);
  for (std::size_t i = 0; i < tr.size(); ++i) {
    EXPECT_NEAR(tr[i].t, static_cast<double>(kSec) + d.times[i], 1e-6);
    // Interpolation of a constant-twist motion: lerp of the translation along an arc, error ≪ 1 mm here.
    EXPECT_LT((tr[i].pose.translation() - truth_at(d.times[i]).translation()).norm(), 1e-3) << i;
  }
  const store::MapInfo info = db.info("yard");
  EXPECT_EQ(info.metadata.extra.at("source"), "wiln map build");
  EXPECT_GT(info.points, 20000);
  const Sharpness s = sharpness(d.db);
  EXPECT_GT(s.wall_points, 500u);
  EXPECT_LT(s.wall, 0.03);
  EXPECT_LT(s.ground, 0.03);
  // The database is sound.
  EXPECT_EQ(wiln_run("map check " + d.db.string()).status, 0);
}

TEST(CliMapBuild, UnstampedNamesMatchPosesInSortedOrder) {
  const Drive d(4, 0.0, false);
  const Out o = wiln_run(d.args());
  ASSERT_EQ(o.status, 0) << o.text;
  EXPECT_TRUE(has(o, "4 scans (matched in order)")) << o.text;
  EXPECT_LT(sharpness(d.db).wall, 0.03);
}

TEST(CliMapBuild, RegisterCorrectsDriftingPoses) {
  // 1 m/s of drift: 0.6 m by the last scan, a blurred wall without registration.
  const Drive d(6, 1.0);
  const Out plain = wiln_run(d.args());
  ASSERT_EQ(plain.status, 0) << plain.text;
  const Sharpness blurred = sharpness(d.db);
  const Out o = wiln_run(d.args("--register --replace --report " + (d.dir / "report.csv").string()));
  ASSERT_EQ(o.status, 0) << o.text;
  const Sharpness sharp = sharpness(d.db);
  std::printf("wall spread: %.4f m with the drifting poses, %.4f m registered\n", blurred.wall_spread,
              sharp.wall_spread);
  // The first scan defines the map frame (its own drift, 0.05 m, stays): compare the wall's spread.
  EXPECT_GT(blurred.wall_spread, 0.06);
  EXPECT_LT(sharp.wall_spread, 0.02);
  EXPECT_LT(sharp.wall_spread, blurred.wall_spread / 3);
  store::MapDatabase db(d.db, store::MapDatabase::Access::ReadOnly);
  const ReferenceTrajectory tr = db.read_trajectory("yard", "scans");
  ASSERT_EQ(tr.size(), 6u);
  for (std::size_t i = 0; i < tr.size(); ++i)  // the first scan defines the map: its drift stays (0.07 m)
    EXPECT_LT((tr[i].pose.translation() - truth_at(d.times[i]).translation()).norm(), 0.10) << i;
  // The report has one row per scan; scans after the first were registered.
  std::ifstream f(d.dir / "report.csv");
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line.rfind("index,file,t,registered", 0), 0u);
  int rows = 0, registered = 0;
  while (std::getline(f, line)) {
    ++rows;
    std::stringstream ss(line);
    std::string c;
    for (int k = 0; k < 4; ++k) std::getline(ss, c, ',');
    registered += c == "1";
  }
  EXPECT_EQ(rows, 6);
  EXPECT_EQ(registered, 5);
}

TEST(CliMapBuild, BadInputIsRefusedWithAMessage) {
  {  // names: some stamped, some not
    const Drive d(2, 0.0);
    io::write_cloud(d.scans / "extra.ply", io::read_cloud(*std::filesystem::directory_iterator(d.scans)));
    const Out o = wiln_run(d.args());
    EXPECT_EQ(o.status, 2) << o.text;
    EXPECT_TRUE(has(o, "extra.ply does not")) << o.text;
  }
  {  // sorted order with a different count
    const Drive d(3, 0.0, false);
    io::write_text_atomic(d.poses, tum_line(1.0, Isometry3::Identity()) + tum_line(2.0, Isometry3::Identity()));
    const Out o = wiln_run(d.args());
    EXPECT_EQ(o.status, 2) << o.text;
    EXPECT_TRUE(has(o, "has 3 scans and")) << o.text;
    EXPECT_TRUE(has(o, "has 2 poses")) << o.text;
  }
  {  // a scan outside the poses' time span
    const Drive d(3, 0.0);
    io::write_text_atomic(d.poses, tum_line(static_cast<double>(kSec) + 0.0, truth_at(0.0)) +
                                       tum_line(static_cast<double>(kSec) + 0.1, truth_at(0.1)));
    const Out o = wiln_run(d.args());
    EXPECT_EQ(o.status, 2) << o.text;
    EXPECT_TRUE(has(o, "no pose for scan cloud_1690000000_150000000.ply")) << o.text;
    EXPECT_FALSE(std::filesystem::exists(d.db)) << "nothing is written before every scan has its pose";
  }
  {  // a truncated scan file: named, and the map is not left half-built under that name
    const Drive d(3, 0.0);
    const auto victim = d.scans / ("cloud_" + std::to_string(kSec) + "_150000000.ply");
    std::filesystem::resize_file(victim, std::filesystem::file_size(victim) / 2);
    const Out o = wiln_run(d.args());
    EXPECT_EQ(o.status, 2) << o.text;
    EXPECT_TRUE(has(o, "cloud_1690000000_150000000.ply")) << o.text;
    EXPECT_TRUE(has(o, "complete: false")) << o.text;
    store::MapDatabase db(d.db, store::MapDatabase::Access::ReadOnly);
    EXPECT_EQ(db.info("yard").metadata.extra.at("complete"), "false");
  }
  {  // not a folder, no clouds, a bad TUM file
    const Drive d(1, 0.0);
    Out o = wiln_run("map build --scans " + d.poses.string() + " --poses " + d.poses.string() + " --db " +
                     d.db.string() + " --name x --quiet");
    EXPECT_EQ(o.status, 2);
    EXPECT_TRUE(has(o, "is not a folder")) << o.text;
    std::filesystem::create_directories(d.dir / "empty");
    o = wiln_run("map build --scans " + (d.dir / "empty").string() + " --poses " + d.poses.string() + " --db " +
                 d.db.string() + " --name x --quiet");
    EXPECT_EQ(o.status, 2);
    EXPECT_TRUE(has(o, "no point-cloud file")) << o.text;
    io::write_text_atomic(d.poses, "1.0 0 0 0 0 0 0\n");
    o = wiln_run(d.args());
    EXPECT_EQ(o.status, 2);
    EXPECT_TRUE(has(o, "poses.tum")) << o.text;
  }
  {  // a NaN bound would switch the check off
    const Drive d(2, 0.0);
    const Out o = wiln_run(d.args("--max-gap nan"));
    EXPECT_NE(o.status, 0) << o.text;
    EXPECT_TRUE(has(o, "--max-gap")) << o.text;
    EXPECT_FALSE(std::filesystem::exists(d.db));
  }
}

TEST(CliMapBuild, AFailedReplacementLeavesTheOldMapAsItWas) {
  const Drive d(4, 0.0);
  ASSERT_EQ(wiln_run(d.args()).status, 0);
  const auto before = [&] {
    store::MapDatabase db(d.db, store::MapDatabase::Access::ReadOnly);
    return std::make_pair(db.info("yard").points, db.read_trajectory("yard", "scans").size());
  }();
  ASSERT_GT(before.first, 1000);
  ASSERT_EQ(before.second, 4u);
  // The replacement's third scan is truncated: the build fails after two scans are in.
  const auto victim = d.scans / ("cloud_" + std::to_string(kSec) + "_250000000.ply");
  std::filesystem::resize_file(victim, std::filesystem::file_size(victim) / 2);
  const Out o = wiln_run(d.args("--replace --register"));
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_TRUE(has(o, "map 'yard' is unchanged")) << o.text;
  {
    store::MapDatabase db(d.db, store::MapDatabase::Access::ReadOnly);
    const auto info = db.info("yard");
    EXPECT_EQ(info.points, before.first);
    EXPECT_EQ(info.metadata.extra.at("complete"), "true");
    EXPECT_EQ(db.read_trajectory("yard", "scans").size(), 4u);
    // What the failed build inserted is kept under the staging name, marked incomplete.
    const std::string staging = store::MapDatabase::staging_name("yard");
    ASSERT_TRUE(db.has_map(staging));
    EXPECT_EQ(db.info(staging).metadata.extra.at("complete"), "false");
  }
  EXPECT_EQ(wiln_run("map check " + d.db.string()).status, 0);
  // Repaired, the replacement takes the old map's place (and the stale staging map is gone).
  const Drive fresh(3, 0.0);
  std::filesystem::copy_file(fresh.scans / ("cloud_" + std::to_string(kSec) + "_250000000.ply"), victim,
                             std::filesystem::copy_options::overwrite_existing);
  const Out ok = wiln_run(d.args("--replace"));
  ASSERT_EQ(ok.status, 0) << ok.text;
  store::MapDatabase db(d.db, store::MapDatabase::Access::ReadOnly);
  EXPECT_EQ(db.info("yard").metadata.extra.at("complete"), "true");
  EXPECT_EQ(db.read_trajectory("yard", "scans").size(), 4u);
  EXPECT_FALSE(db.has_map(store::MapDatabase::staging_name("yard")));
  EXPECT_EQ(db.maps().size(), 1u);
}

TEST(CliMapBuild, TheConfigurationsStoreSectionIsUsed) {
  // Compression level 0 against 9: the cells' stored size shows which one wrote them.
  const Drive d(3, 0.0);
  std::int64_t bytes[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    const auto cfg = d.dir / ("store" + std::to_string(i) + ".yaml");
    io::write_text_atomic(cfg, std::string("store:\n  compression_level: ") + (i == 0 ? "0" : "9") +
                                   "\n  synchronous: normal\n");
    const Out o = wiln_run(d.args("--replace --config " + cfg.string()));
    ASSERT_EQ(o.status, 0) << o.text;
    bytes[i] = store::MapDatabase(d.db, store::MapDatabase::Access::ReadOnly).info("yard").bytes;
  }
  std::printf("cell bytes: %lld at level 0, %lld at level 9\n", static_cast<long long>(bytes[0]),
              static_cast<long long>(bytes[1]));
  EXPECT_GT(bytes[0], bytes[1] * 11 / 10);
}

namespace {
// Gives every scan of the drive per-point times spread evenly over 0 … span s after its stamp.
void add_point_times(const Drive& d, float span) {
  for (const auto& e : std::filesystem::directory_iterator(d.scans)) {
    PointCloud c = io::read_cloud(e.path());
    auto& time = c.add_descriptor(descriptor::kTime, 1);
    for (Eigen::Index i = 0; i < c.size(); ++i) time(0, i) = span * static_cast<float>(i) / static_cast<float>(c.size() - 1);
    io::write_cloud(e.path(), c);
  }
}
}  // namespace

TEST(CliMapBuild, DeskewedScansStoreThePoseOfTheirReferenceTime) {
  // Scans with per-point times 0 … 50 ms deskewed to their end (prior.deskew.reference: end): the "scans"
  // trajectory holds each scan's end time with the pose at that time (before, the name's time with that pose).
  const Drive d(3, 0.0);
  add_point_times(d, 0.05f);
  const auto cfg = d.dir / "end.yaml";
  io::write_text_atomic(cfg, "prior:\n  deskew:\n    reference: end\n");
  const Out o = wiln_run(d.args("--deskew --config " + cfg.string()));
  ASSERT_EQ(o.status, 0) << o.text;
  store::MapDatabase db(d.db, store::MapDatabase::Access::ReadOnly);
  const ReferenceTrajectory tr = db.read_trajectory("yard", "scans");
  ASSERT_EQ(tr.size(), 3u);
  for (std::size_t i = 0; i < tr.size(); ++i) {
    EXPECT_NEAR(tr[i].t, static_cast<double>(kSec) + d.times[i] + 0.05, 1e-6) << i;
    EXPECT_LT((tr[i].pose.translation() - truth_at(d.times[i] + 0.05).translation()).norm(), 1e-3) << i;
  }
}

TEST(CliMapBuild, NumberedScansMatchPosesInNaturalOrder) {
  // scan_1 … scan_11: in string order scan_10 and scan_11 would come between scan_1 and scan_2 and take the
  // poses of scans 2 and 3. The report lists the files in the order they were matched.
  const Drive d(11, 0.0, false);
  const auto report = d.dir / "report.csv";
  const Out o = wiln_run(d.args("--report " + report.string()));
  ASSERT_EQ(o.status, 0) << o.text;
  EXPECT_TRUE(has(o, "matched in order")) << o.text;
  std::ifstream f(report);
  std::string line;
  std::getline(f, line);
  for (int i = 0; i < 11; ++i) {
    ASSERT_TRUE(std::getline(f, line)) << i;
    EXPECT_EQ(line.substr(0, line.find(',', line.find(',') + 1)), std::to_string(i) + ",scan_" + std::to_string(i + 1) + ".ply");
  }
  // The same map as from zero-padded names (scan_01 …), whose string order is already the right one.
  const auto padded = d.dir / "padded";
  std::filesystem::create_directories(padded);
  for (int i = 1; i <= 11; ++i)
    std::filesystem::copy_file(d.scans / ("scan_" + std::to_string(i) + ".ply"),
                               padded / ((i < 10 ? "scan_0" : "scan_") + std::to_string(i) + ".ply"));
  const auto db2 = d.dir / "padded.wiln";
  ASSERT_EQ(wiln_run("map build --scans " + padded.string() + " --poses " + d.poses.string() + " --db " +
                     db2.string() + " --name yard --quiet")
                .status,
            0);
  store::MapDatabase a(d.db, store::MapDatabase::Access::ReadOnly), b(db2, store::MapDatabase::Access::ReadOnly);
  EXPECT_EQ(a.info("yard").points, b.info("yard").points);
  EXPECT_EQ(a.info("yard").cells, b.info("yard").cells);
  EXPECT_EQ(a.info("yard").bytes, b.info("yard").bytes);
}

TEST(CliMapBuild, ADeskewThatRunsOutOfPosesFailsBeforeBuilding) {
  // Per-point times 0 … 50 ms after each stamp, poses ending at the last scan's stamp: the last sweep cannot be
  // deskewed. That is found before the first scan is inserted, not after every other scan is in.
  const Drive d(3, 0.0);
  add_point_times(d, 0.05f);
  std::string tum;
  for (int k = 0; k <= 5; ++k) tum += tum_line(static_cast<double>(kSec) + 0.05 * k, truth_at(0.05 * k));
  io::write_text_atomic(d.poses, tum);
  const Out o = wiln_run(d.args("--deskew"));
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_TRUE(has(o, "cannot deskew scan cloud_1690000000_250000000.ply")) << o.text;
  EXPECT_FALSE(std::filesystem::exists(d.db)) << "nothing is written before the ends of the drive are covered";
  // With poses to the end of the last sweep it builds.
  tum += tum_line(static_cast<double>(kSec) + 0.30, truth_at(0.30));
  io::write_text_atomic(d.poses, tum);
  const Out ok = wiln_run(d.args("--deskew"));
  EXPECT_EQ(ok.status, 0) << ok.text;
  EXPECT_TRUE(has(ok, "deskewed 3 of 3 scans")) << ok.text;
}

TEST(CliMapBuild, ScanFilesAreNeverLeftOutSilently) {
  {  // an upper-case extension is a scan like the others
    const Drive d(3, 0.0);
    const auto f = d.scans / ("cloud_" + std::to_string(kSec) + "_150000000.ply");
    std::filesystem::rename(f, d.scans / ("cloud_" + std::to_string(kSec) + "_150000000.PLY"));
    const Out o = wiln_run(d.args());
    ASSERT_EQ(o.status, 0) << o.text;
    EXPECT_TRUE(has(o, "3 scans")) << o.text;
  }
  {  // a dangling link named like a scan is an error naming it
    const Drive d(2, 0.0);
    std::filesystem::create_symlink(d.dir / "nowhere.ply", d.scans / ("cloud_" + std::to_string(kSec) + "_900000000.ply"));
    const Out o = wiln_run(d.args());
    EXPECT_EQ(o.status, 2) << o.text;
    EXPECT_TRUE(has(o, "cloud_1690000000_900000000.ply is not a readable file")) << o.text;
  }
}

// norlab_icp_mapper's four real scans with their ICP-odometry poses (trajectory.csv, ROS Odometry columns,
// converted here to TUM): deskewed with those poses, every scan after the first registers with a centimetre
// correction.
TEST(CliMapBuild, NorlabIcpMapperScans) {
  WILN_REQUIRE_DATA("norlab_icp_mapper/scans");
  const auto src = test::data_dir() / "norlab_icp_mapper";
  store::fixtures::TempDir dir;
  std::string tum;
  for (const auto& p : test::read_odometry_csv(src / "trajectory.csv")) tum += tum_line(p.t(), p.pose);
  io::write_text_atomic(dir / "poses.tum", tum);
  const Out o = wiln_run("map build --scans " + (src / "scans").string() + " --poses " + (dir / "poses.tum").string() +
                         " --db " + (dir / "m.wiln").string() + " --name norlab --register --deskew --quiet --report " +
                         (dir / "r.csv").string());
  ASSERT_EQ(o.status, 0) << o.text;
  EXPECT_TRUE(has(o, "4 scans (matched by time), 3 registered, 0 skipped")) << o.text;
  // Their per-point `t` field and the poses (10 Hz, covering every sweep) deskew them.
  EXPECT_TRUE(has(o, "deskewed 4 of 4 scans")) << o.text;
  std::ifstream f(dir / "r.csv");
  std::string line;
  std::getline(f, line);
  int rows = 0;
  while (std::getline(f, line)) {
    std::vector<std::string> c;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    ASSERT_EQ(c.size(), 15u) << line;
    if (rows > 0) {
      EXPECT_LT(std::stod(c[9]), 0.10) << line;  // correction_m: the robot is nearly static
    }
    ++rows;
  }
  EXPECT_EQ(rows, 4);
  EXPECT_EQ(wiln_run("map check " + (dir / "m.wiln").string()).status, 0);
}

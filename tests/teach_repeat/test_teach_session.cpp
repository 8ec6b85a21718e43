// A teach session end to end without the simulator: a robot driving at 1 m/s through the analytic yard of the
// mapping tests, IMU at 100 Hz, wheels at 10 Hz, a sweep every 0.1 s. With the map update in the background
// (mapping.background_update, the default) and without, the teach must localize as well, put every accepted
// scan in the map, build the same-sized map, and carry update times in its records; no map job failed.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "../mapping/synthetic_scans.hpp"
#include "test_support.hpp"
#include "wiln/store/map_database.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"
#include "wiln/teach_repeat/teach_session.hpp"

using namespace wiln;

namespace {

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    path = std::filesystem::temp_directory_path() /
           ("wiln_teach_test_" + std::to_string(::getpid()) + "_" + std::to_string(std::random_device{}()));
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

struct TeachResult {
  std::vector<teach_repeat::SweepRecord> records;
  double max_horizontal_error = 0, max_vertical_error = 0;  // m, taught pose against the truth
  std::int64_t map_points = 0;
  std::size_t path_poses = 0;
  std::int64_t map_updates = 0;  // scans the map took
};

TeachResult teach(bool background, std::mt19937_64& rng) {
  TempDir dir;
  teach_repeat::PipelineConfig config = teach_repeat::load_pipeline_config("");
  config.mapping.background_update = background;
  const Isometry3 robot_lidar = config.localizer.prior.robot_to_lidar;
  const test::Scene scene = test::yard_scene();
  test::ScanOptions so;
  so.azimuth_step_deg = 0.8;
  const double v = 1.0, x0 = -12.0;
  // (The default extrinsic is the identity: the robot frame is the lidar's, 1 m above the yard's ground.)
  auto world_robot = [&](double t) { return test::pose_xyz_yaw(x0 + v * std::max(0.0, t - 1.0), 0.5, 1.0, 0.0); };

  TeachResult r;
  {
    teach_repeat::TeachSession session(config, dir.path / "maps.db", "yard", store::MapMetadata{});
    double t0 = 0;
    for (int i = 0; i <= 400; ++i) {  // 1 s at rest, then 3 s at 1 m/s
      const double t = 0.01 * i;
      prior::ImuSample s;
      s.t = t;
      s.accel = Eigen::Vector3d(0, 0, 9.81);
      session.add_imu(s);
      if (i % 10 == 0) {
        const double speed = t > 1.0 ? v : 0.0;
        session.add_wheels(prior::WheelSample{t, speed, speed});
      }
      if (!session.started() && t >= 0.5 && session.prior_ready()) {
        t0 = session.prior_newest();
        session.start(Isometry3::Identity(), t0);
      }
      // A sweep at t (no motion within it: the scans are taken from one pose), once the prior covers it.
      if (session.started() && i % 10 == 5 && i >= 60) {
        const double ts = t - 0.01;
        PointCloud sweep = test::scan_scene(scene, world_robot(ts) * robot_lidar, rng, so);
        sweep.stamp = ts;
        r.records.push_back(session.process_sweep(std::move(sweep)));
        const Isometry3 truth = world_robot(t0).inverse() * world_robot(ts);
        const auto& loc = r.records.back().localization;
        if (loc.has_pose) {
          const Eigen::Vector3d e = loc.map_robot.translation() - truth.translation();
          r.max_horizontal_error = std::max(r.max_horizontal_error, e.head<2>().norm());
          r.max_vertical_error = std::max(r.max_vertical_error, std::abs(e.z()));
        }
      }
    }
    r.map_updates = session.map_updates();
    EXPECT_FALSE(session.wait_for_map().has_value());
    r.path_poses = session.finish().size();
    EXPECT_FALSE(session.take_map_failure().has_value());
  }
  store::MapDatabase db(dir.path / "maps.db", store::MapDatabase::Access::ReadOnly);
  r.map_points = db.info("yard").points;
  return r;
}

}  // namespace

TEST(TeachSession, TheMapUpdateInTheBackgroundTeachesWhatTheSynchronousOneTeaches) {
  WILN_SEEDED_RNG();
  std::mt19937_64 same = rng;  // the same scans for both
  const TeachResult bg = teach(true, rng), sync = teach(false, same);
  for (const TeachResult* r : {&bg, &sync}) {
    SCOPED_TRACE(r == &bg ? "background" : "synchronous");
    ASSERT_GE(r->records.size(), 30u);
    for (const auto& rec : r->records) {
      EXPECT_TRUE(rec.localization.accepted) << rec.localization.cause;
      EXPECT_TRUE(rec.map_error.empty()) << rec.map_error;
    }
    // 3 m driven along the yard, 2 cm range noise: the walls hold x and y, the ground z (measured ≤ 1.1 cm).
    EXPECT_LT(r->max_horizontal_error, 0.02);
    EXPECT_LT(r->max_vertical_error, 0.02);
    EXPECT_GT(r->map_points, 5000);
    EXPECT_GT(r->path_poses, 40u);  // ≈ 3 m at d_ref = 5 cm
  }
  // Every accepted sweep entered the map (every_scan), in the background too: none dropped, none lost at the end.
  EXPECT_EQ(bg.map_updates, static_cast<std::int64_t>(bg.records.size()));
  EXPECT_EQ(sync.map_updates, static_cast<std::int64_t>(sync.records.size()));
  // Update times reach the records: with one job waiting behind the running one, record k has seen at least
  // k − 2 updates complete (a descheduled thread may make two records in a row see none); the synchronous
  // teach's records each carry their own.
  std::size_t timed = 0;
  for (const auto& rec : bg.records) timed += std::isfinite(rec.map_update_ms) && rec.map_update_ms > 0;
  EXPECT_GE(3 * timed + 2, bg.records.size());
  for (const auto& rec : sync.records) EXPECT_GT(rec.map_update_ms, 0.0);
  // The same scans, poses millimetres apart (the snapshots differ): ρ and the dynamic filter decide a few points
  // otherwise.
  std::printf("[ measured ] map points: background %lld, synchronous %lld\n", static_cast<long long>(bg.map_points),
              static_cast<long long>(sync.map_points));
  EXPECT_NEAR(static_cast<double>(bg.map_points), static_cast<double>(sync.map_points), 0.01 * sync.map_points);
}

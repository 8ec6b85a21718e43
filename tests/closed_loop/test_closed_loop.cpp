// Closed loop in the simulator (issue 6, "Tests in CI") at Table 1's parameters: the first 45 m of path C taught
// by the scripted operator, then repeated by wiln itself at v_nom = 1.5 m/s, with the acceptance bounds of the
// issue. (45 m: Table 1's map density makes a teach cost ≈ 0.3 s of CPU per sweep — BENCHMARKS.md; the 200 m
// closed loop in the reduced world, test_closed_loop_long.cpp, runs the one-core profile; the whole-path
// acceptance runs are in BENCHMARKS.md.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>

#include "wiln/closed_loop/closed_loop.hpp"
#include "wiln/closed_loop/recording_replay.hpp"
#include "wiln/closed_loop/replay.hpp"
#include "wiln/sim/drive.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/store/map_database.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"
#include "closed_loop_checks.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace wiln;

namespace {

test::TaughtRoad& fixture() {
  // The first 40 s of path C: 2 s at rest, then ≈ 45 m of the forest road, at Table 1's parameters.
  static test::TaughtRoad f("loop", test::default_sim_config(), 3, "config/wiln.yaml", "C", "C-short", 40);
  return f;
}

}  // namespace

TEST(ClosedLoop, TeachBuildsAMapAndAPathCloseToTheTruth) {
  auto& f = fixture();
  const auto& s = f.teach.summary;
  EXPECT_EQ(s.collisions, 0);
  EXPECT_GT(s.distance_m, 40.0);
  EXPECT_GT(s.sweeps, 380);
  // The teach's own drift against ground truth stays small over 45 m of forest road.
  EXPECT_LT(s.localization_error_max_m, 0.15);
  store::MapDatabase db(f.db, store::MapDatabase::Access::ReadOnly);
  const auto info = db.info("C-short");
  EXPECT_GT(info.points, 50000);
  EXPECT_EQ(info.metadata.extra.at("complete"), "true");
  const auto path = db.read_trajectory("C-short", "path");
  EXPECT_GT(path.size(), 700u);  // one pose every d_ref = 5 cm
  std::vector<double> steps;
  for (std::size_t i = 1; i < path.size(); ++i)
    if (path[i].segment == path[i - 1].segment)
      steps.push_back((path[i].pose.translation() - path[i - 1].pose.translation()).norm());
  std::sort(steps.begin(), steps.end());
  ASSERT_FALSE(steps.empty());
  // A pose is kept once the robot is d_ref = 5 cm from the last one, checked at the prior's 100 Hz (≤ 1.5 cm
  // per sample): between 5 and 6.5 cm, although sweeps come every 12 cm of driving.
  std::printf("[ measured ] reference path: %zu poses, median spacing %.4f m\n", path.size(), steps[steps.size() / 2]);
  EXPECT_GE(steps[steps.size() / 2], 0.05);
  EXPECT_LT(steps[steps.size() / 2], 0.065);
  EXPECT_TRUE(db.check().sound());
  EXPECT_TRUE(fs::exists(f.dir / "teach" / "summary.json"));
}

TEST(ClosedLoop, RepeatInClearWeatherMeetsTheIssueBounds) {
  auto& f = fixture();
  closed_loop::RepeatRunOptions r = f.repeat_options();
  r.out = f.dir / "repeat";
  const auto out = f.repeat(r);
  const auto& s = out.summary;
  test::expect_repeat_meets_issue_bounds(s, "repeat clear");
  EXPECT_LE(s.localization_error_median_m, 0.10);
  EXPECT_TRUE(fs::exists(f.dir / "repeat" / "summary.json"));
  EXPECT_TRUE(fs::exists(f.dir / "repeat" / "sweeps.csv"));
}

TEST(ClosedLoop, RepeatFromTheEndInSnowfall) {
  auto& f = fixture();
  closed_loop::RepeatRunOptions r = f.repeat_options(true);
  r.seed = 9;
  const auto out = f.repeat(r, "snowfall");
  test::expect_repeat_meets_issue_bounds(out.summary, "repeat from the end in snowfall");
}

TEST(ClosedLoop, AWrongInitialPoseIsRefusedNotFollowed) {
  auto& f = fixture();
  closed_loop::RepeatRunOptions r = f.repeat_options();
  r.marker_error_translation = 0;  // the robot is where the path starts...
  r.marker_error_yaw = 0;
  r.given_pose_offset = from_xyz_rpy(6.0, 0, 0, 0, 0, 0.6);  // ...but the operator gives a pose 6 m and 34° off
  r.max_interventions = 0;
  const auto out = f.repeat(r);
  const auto& s = out.summary;
  EXPECT_FALSE(s.completed);
  ASSERT_FALSE(s.interventions.empty());
  EXPECT_NE(s.interventions.front().cause.find("initialization refused"), std::string::npos)
      << s.interventions.front().cause;
  EXPECT_LT(s.distance_m, 0.5);  // it never drove off on a wrong pose
}

// Replays of recorded drives (issue 6 `--recording`, issue 7 `--bag`): the same pipeline fed from a simulator
// recording on disk instead of the simulator in-process.
namespace {

// The sweeps of a replay whose two cross-track errors are known: the report's (estimated pose against the
// taught path) and the physical one (true pose against the true taught path).
std::vector<double> cross_track_disagreement(const analysis::RunSeries& series) {
  std::vector<double> d;
  for (const auto& r : series.records)
    if (!std::isnan(r.cross_track) && !std::isnan(r.cross_track_true))
      d.push_back(std::abs(r.cross_track - r.cross_track_true));
  std::sort(d.begin(), d.end());
  return d;
}

// Another drive of the taught road (other sensor noise, other operator steering), recorded to f.dir / name.
sim::DriveSummary record_drive(test::TaughtRoad& f, double duration, std::uint64_t seed, const std::string& name) {
  sim::DriveOptions d;
  d.path = "C";
  d.duration = duration;  // the first 2 s at rest
  d.seed = seed;
  return sim::run_drive(f.world, f.sim, d, f.dir / name);
}

// A localization replay of the recorded drive `rec` against map `map` of `db`, with the recording's robot geometry.
closed_loop::RunOutcome localize_replay(test::TaughtRoad& f, const fs::path& rec, const fs::path& db,
                                        const std::string& map, const fs::path& out,
                                        closed_loop::ReplayCounts* counts = nullptr) {
  const auto manifest = closed_loop::read_recording_manifest(rec);
  closed_loop::ReplayOptions o;
  o.db = db;
  o.map_name = map;
  o.out = out;
  closed_loop::Replay replay(closed_loop::ReplayMode::Localize,
                             closed_loop::with_robot_geometry(f.pipeline, manifest.base_lidar, manifest.base_imu,
                                                              manifest.track_width),
                             o);
  closed_loop::replay_recording(rec, replay);
  auto outcome = replay.finish();
  if (counts) *counts = replay.counts();
  return outcome;
}

}  // namespace

TEST(ClosedLoop, LocalizationReplayOfARecordedDriveMatchesTheTruth) {
  auto& f = fixture();
  const fs::path rec = f.dir / "recorded_drive";
  const auto drive = record_drive(f, 16, 5, "recorded_drive");  // ≈ 15 m of road
  ASSERT_GT(drive.sweeps, 150);

  EXPECT_EQ(closed_loop::read_recording_manifest(rec).world_seed, f.world.seed);
  closed_loop::ReplayCounts c;
  const auto out = localize_replay(f, rec, f.db, "C-short", f.dir / "localize_replay", &c);
  const auto& s = out.summary;
  // Every sweep after the IMU's settle second is used (the last one through the prior's short extrapolation:
  // the recording stops before the IMU sample that would cover its end); the goal may end the replay early.
  EXPECT_EQ(c.sweeps_received, drive.sweeps);
  EXPECT_EQ(c.dropped_uncovered, 0);
  EXPECT_LE(c.dropped_before_start, 11);
  EXPECT_GE(c.sweeps_processed + c.dropped_after_stop, drive.sweeps - 11);
  EXPECT_TRUE(s.interventions.empty()) << s.interventions.front().cause;
  // Localized in the map taught by another drive, against ground truth in the map's local frame.
  EXPECT_LE(s.localization_error_median_m, 0.10);
  EXPECT_LE(s.localization_error_max_m, 0.30);
  // The offline cross-track error (what the report computed on its recorded runs) agrees with the physical one.
  const auto dis = cross_track_disagreement(out.series);
  ASSERT_GT(dis.size(), 100u);
  std::printf("[ measured ] localization replay: %lld sweeps, localization error median %.3f max %.3f m, "
              "cross-track median %.3f m, |estimated - true cross-track| median %.3f max %.3f m\n",
              static_cast<long long>(c.sweeps_processed), s.localization_error_median_m, s.localization_error_max_m,
              s.cross_track_median_m, dis[dis.size() / 2], dis.back());
  EXPECT_LE(dis[dis.size() / 2], 0.10);
  EXPECT_TRUE(fs::exists(f.dir / "localize_replay" / "summary.json"));
}
// (Teaching from a recording, with its stored truth, is tested end to end in tests/cli/test_cli_replay.cpp.)

// A recorded drive whose IMU stream has a 120 ms hiccup (12 lost messages: more than the prior's 50 ms gap
// bound). The sweeps that need the missing interval fail their localization with the prior's cause, as a real
// robot's would; the replay goes on and writes its results (before, the gap threw out of the replay: no
// sweeps.csv, no summary).
TEST(ClosedLoop, AnImuGapFailsTheSweepsItCoversNotTheRun) {
  auto& f = fixture();
  const fs::path rec = f.dir / "gap_drive";
  const auto drive = record_drive(f, 9, 6, "gap_drive");  // ≈ 8 m of road
  ASSERT_GT(drive.sweeps, 80);
  // Drop the IMU messages of 5.03 … 5.15 s.
  {
    std::ifstream in(rec / "imu.csv");
    std::ostringstream out;
    std::string line;
    std::getline(in, line);
    out << line << "\n";
    int dropped = 0;
    while (std::getline(in, line)) {
      const double t = std::stod(line.substr(0, line.find(',')));
      if (t > 5.025 && t < 5.155) {
        ++dropped;
        continue;
      }
      out << line << "\n";
    }
    ASSERT_GE(dropped, 12);
    std::ofstream(rec / "imu.csv", std::ios::trunc) << out.str();
  }
  const auto manifest = closed_loop::read_recording_manifest(rec);
  for (const auto mode : {closed_loop::ReplayMode::Localize, closed_loop::ReplayMode::Teach}) {
    const bool teach = mode == closed_loop::ReplayMode::Teach;
    closed_loop::ReplayOptions o;
    o.db = teach ? f.dir / "gap_teach.db" : f.db;
    o.map_name = teach ? "gap" : "C-short";
    o.out = f.dir / (teach ? "gap_teach" : "gap_localize");
    closed_loop::Replay replay(mode,
                               closed_loop::with_robot_geometry(f.pipeline, manifest.base_lidar, manifest.base_imu,
                                                                manifest.track_width),
                               o);
    ASSERT_NO_THROW(closed_loop::replay_recording(rec, replay)) << (teach ? "teach" : "localize");
    const auto out = replay.finish();
    const auto& c = replay.counts();
    // The sweeps overlapping the gap (5.03 … 5.15 s: those starting at 5.0 and 5.1, and 4.9 for its deskewing's
    // end) failed with the prior's cause; every other sweep localized.
    int gap_failures = 0, other_failures = 0;
    for (const auto& r : out.series.records) {
      if (r.accepted != 0) continue;
      (r.t > 4.85 && r.t < 5.2 ? gap_failures : other_failures) += 1;
    }
    EXPECT_GE(gap_failures, 1) << (teach ? "teach" : "localize");
    EXPECT_LE(gap_failures, 3) << (teach ? "teach" : "localize");
    EXPECT_EQ(other_failures, 0) << (teach ? "teach" : "localize");
    EXPECT_GE(c.sweeps_processed + c.dropped_after_stop, drive.sweeps - 12);
    EXPECT_TRUE(fs::exists(o.out / "summary.json"));
    EXPECT_TRUE(fs::exists(o.out / "sweeps.csv"));
    EXPECT_LE(out.summary.localization_error_max_m, 0.30) << (teach ? "teach" : "localize");
    if (!teach) {
      // The repeat stopped for it, and that stop is in the summary although it resumed by itself.
      ASSERT_FALSE(out.summary.localization_stops.empty());
      const std::string& cause = out.summary.localization_stops.front().cause;
      EXPECT_TRUE(cause.rfind("deskew:", 0) == 0 || cause.rfind("prior:", 0) == 0) << cause;
      EXPECT_TRUE(out.summary.interventions.empty()) << out.summary.interventions.front().cause;
    }
    if (teach) {
      // The teach kept its path through the gap (poses from the prior on either side of it) and finished.
      store::MapDatabase db(o.db, store::MapDatabase::Access::ReadOnly);
      EXPECT_EQ(db.info("gap").metadata.extra.at("complete"), "true");
      const auto path = db.read_trajectory("gap", "path");
      ASSERT_GT(path.size(), 100u);
      double worst = 0;
      for (std::size_t i = 1; i < path.size(); ++i)
        worst = std::max(worst, (path[i].pose.translation() - path[i - 1].pose.translation()).norm());
      EXPECT_LT(worst, 0.3);  // no hole in the path wider than the 120 ms gap at ≈ 1.2 m/s (plus d_ref)
    }
  }
}


// Changed copies of the fixture's map database: its taught path edited (and the true path kept index for index).
namespace {

fs::path copy_with_edited_path(test::TaughtRoad& f, const std::string& name,
                               const std::function<void(ReferenceTrajectory& path, ReferenceTrajectory& truth)>& edit) {
  const fs::path db = f.dir / (name + ".db");
  fs::remove(db);
  {
    // Reading through SQLite (not copying the file): whatever the fixture's write-ahead log holds comes along.
    store::MapDatabase from(f.db, store::MapDatabase::Access::ReadOnly);
    ReferenceTrajectory path = from.read_trajectory(f.map_name, "path");
    ReferenceTrajectory truth = from.read_trajectory(f.map_name, closed_loop::kTruthTrajectory);
    edit(path, truth);
    fs::copy_file(f.db, db);
    store::MapDatabase to(db, store::MapDatabase::Access::ReadWrite);
    to.write_trajectory(f.map_name, "path", path);
    to.write_trajectory(f.map_name, closed_loop::kTruthTrajectory, truth);
  }
  return db;
}

// Arc length along a trajectory at each pose.
std::vector<double> arc_lengths(const ReferenceTrajectory& t) {
  std::vector<double> s(t.size(), 0.0);
  for (std::size_t i = 1; i < t.size(); ++i)
    s[i] = s[i - 1] + (t[i].pose.translation() - t[i - 1].pose.translation()).head<2>().norm();
  return s;
}

// Moves pose i `by` metres to the left of its heading.
void shift_left(ReferencePose& p, double by) { p.pose.translation() += p.pose.linear() * Eigen::Vector3d(0, by, 0); }

}  // namespace

// The taught path's last 0.6 m bent 0.5 m to the side: at v_min the robot cannot converge within τ_g, and passes
// the end 0.3–0.5 m from it (within τ_w). The path is done and nobody has to come: it ends the run, completed,
// with the miss in goal_distance_m — not an intervention (before, it counted as one and the operator was sent).
TEST(ClosedLoop, AGoalPassedLaterallyEndsTheRunWithoutAnIntervention) {
  auto& f = fixture();
  const fs::path db = copy_with_edited_path(f, "bent_end", [](ReferenceTrajectory& path, ReferenceTrajectory& truth) {
    // The first 10 m after the robot starts moving, so that the run is short.
    const std::vector<double> s = arc_lengths(path);
    std::size_t n = 0;
    while (n < path.size() && s[n] < 10.0) ++n;
    path.resize(n);
    truth.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      if (s[i] > s[n - 1] - 0.6) shift_left(path[i], 0.5);
  });
  closed_loop::RepeatRunOptions r = f.repeat_options();
  r.db = db;
  r.out = f.dir / "bent_end_repeat";
  const auto out = f.repeat(r);
  const auto& s = out.summary;
  std::printf("[ measured ] goal passed: %.1f m driven, goal distance %.3f m, %zu interventions\n", s.distance_m,
              s.goal_distance_m, s.interventions.size());
  EXPECT_TRUE(s.completed);
  EXPECT_TRUE(s.interventions.empty()) << s.interventions.front().cause;
  EXPECT_GT(s.goal_distance_m, 0.15);  // farther than τ_g: passed, not reached
  EXPECT_LT(s.goal_distance_m, 1.0);   // within τ_w
  EXPECT_EQ(s.collisions, 0);
  std::ifstream json(r.out / "summary.json");
  std::stringstream text;
  text << json.rdbuf();
  EXPECT_NE(text.str().find("\"goal_distance_m\": 0."), std::string::npos) << text.str();
}

// A localization replay of a drive that leaves the taught path for a while (here the path is moved 1.5 m aside
// over 3 m; the recorded robot drove the road): a safety stop, and as nobody can put a recorded robot back,
// every sweep of the excursion would stop again. One excursion is one intervention; back on the path, the
// replay follows again (before, each of those sweeps counted).
TEST(ClosedLoop, AnExcursionOffThePathInALocalizeReplayIsOneIntervention) {
  auto& f = fixture();
  const fs::path db = copy_with_edited_path(f, "moved_middle", [](ReferenceTrajectory& path, ReferenceTrajectory&) {
    const std::vector<double> s = arc_lengths(path);
    for (std::size_t i = 0; i < path.size(); ++i)
      if (s[i] > 6.0 && s[i] < 9.0) shift_left(path[i], 1.5);
  });
  const fs::path rec = f.dir / "excursion_drive";
  const auto drive = record_drive(f, 14, 7, "excursion_drive");  // ≈ 13 m of road
  ASSERT_GT(drive.sweeps, 130);
  const auto out = localize_replay(f, rec, db, f.map_name, f.dir / "excursion_localize");
  const auto& s = out.summary;
  ASSERT_EQ(s.interventions.size(), 1u);
  EXPECT_EQ(s.interventions.front().cause.rfind("safety_stop", 0), 0u) << s.interventions.front().cause;
  EXPECT_GT(s.interventions.front().distance_m, 5.0);
  EXPECT_LT(s.interventions.front().distance_m, 7.5);
  // Followed again after it: the last sweeps have the controller's cross-track error of a robot on the path.
  ASSERT_FALSE(out.series.records.empty());
  int following_after = 0;
  for (const auto& row : out.series.records)
    if (row.distance > 10.0 && !std::isnan(row.cross_track) && row.cross_track < 0.3) ++following_after;
  std::printf("[ measured ] excursion: %zu intervention(s), %d sweeps followed after it\n", s.interventions.size(),
              following_after);
  EXPECT_GT(following_after, 10);
}

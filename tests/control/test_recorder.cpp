// ReferencePathRecorder (report §3.4, ALGORITHMS.md §7): d_ref subsampling, driving direction with hysteresis,
// segment splits at reversals and in-place turns, smoothing, bad input, configuration.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "fixtures.hpp"
#include "test_support.hpp"
#include "wiln/control/reference_path.hpp"
#include "wiln/control/reference_path_recorder.hpp"
#include "wiln/core/error.hpp"

using namespace wiln;
using namespace wiln::control;
using namespace wiln::control::test;

namespace {
// Robot poses every `step` metres along planar samples (spaced 0.05 m or finer), driven forwards or backwards.
std::vector<Pose2D> drive(const std::vector<Sample2D>& path, int direction, double step) {
  std::vector<Pose2D> out;
  double acc = 0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (i > 0) acc += std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
    if (i == 0 || acc >= step - 1e-12) {
      out.push_back({path[i].x, path[i].y, path[i].heading + (direction < 0 ? kPi : 0.0)});
      acc = 0;
    }
  }
  return out;
}

// Spinning on the spot from yaw0 to yaw1, with a small random drift of the robot origin.
std::vector<Pose2D> spin(double x, double y, double yaw0, double yaw1, double dyaw) {
  std::vector<Pose2D> out;
  const int n = static_cast<int>(std::ceil(std::abs(yaw1 - yaw0) / dyaw));
  for (int i = 1; i <= n; ++i) {
    const double a = static_cast<double>(i) / n;
    out.push_back({x + 0.02 * std::sin(a * kPi), y + 0.015 * std::sin(2 * a * kPi), yaw0 + a * (yaw1 - yaw0)});
  }
  return out;
}

template <class V>
void append_poses(V& a, const V& b) {
  a.insert(a.end(), b.begin(), b.end());
}

struct Noise {
  double position = 0, yaw = 0;
};

ReferenceTrajectory record(const std::vector<Pose2D>& poses, RecorderConfig c, Noise noise, std::mt19937_64& rng,
                           double rate = 10.0) {
  ReferencePathRecorder rec(c);
  std::normal_distribution<double> np(0, noise.position), ny(0, noise.yaw);
  double t = 100.0;
  for (const Pose2D& p : poses) {
    const double ex = noise.position > 0 ? np(rng) : 0, ey = noise.position > 0 ? np(rng) : 0;
    const double eyaw = noise.yaw > 0 ? ny(rng) : 0;
    rec.add(t, from_xyz_rpy(p.x + ex, p.y + ey, 0.3, 0, 0, p.yaw + eyaw));
    t += 1.0 / rate;
  }
  return rec.finish();
}

int count_segments(const ReferenceTrajectory& t) {
  int n = 1;
  for (std::size_t i = 1; i < t.size(); ++i) n += t[i].segment != t[i - 1].segment;
  return n;
}
}  // namespace

TEST(Recorder, KeepsPosesAtLeastDrefApart) {
  WILN_SEEDED_RNG();
  // 100 Hz localization at 1 m/s (1 cm steps) on a curvy path with 5 mm noise: every kept pose is ≥ d_ref from
  // the previous one, and not much farther (the next pose that qualifies is kept).
  auto path = concat(line(0, 0, 0, 10.0, 0.01), arc(10, 0, 0, 6.0, true, 8.0, 0.01));
  path = concat(path, arc(path.back().x, path.back().y, path.back().heading, 4.0, false, 6.0, 0.01));
  const auto poses = drive(path, 1, 0.01);
  const RecorderConfig c;
  const ReferenceTrajectory t = record(poses, c, {0.005, 0.002}, rng, 100.0);
  ASSERT_EQ(count_segments(t), 1);
  double max_gap = 0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double d = (t[i].pose.translation() - t[i - 1].pose.translation()).norm();
    EXPECT_GE(d, c.d_ref);
    max_gap = std::max(max_gap, d);
    EXPECT_EQ(t[i].direction, 1);
    EXPECT_GT(t[i].t, t[i - 1].t);
  }
  // The first pose past d_ref is kept: beyond d_ref by at most one 1 cm step plus the jump of the candidate's
  // noise between two scans (σ√2 = 7 mm; 5 of them).
  EXPECT_LT(max_gap, c.d_ref + 0.01 + 5 * 0.005 * std::sqrt(2.0));
  const double length = 24.0;
  EXPECT_NEAR(static_cast<double>(t.size()), length / 0.055, length / 0.055 * 0.15);
}

TEST(Recorder, KeepsEveryScanWhenScansAreFartherThanDref) {
  // 10 Hz at 1.5 m/s: 15 cm between scans, every scan pose is kept (exactly).
  std::mt19937_64 rng(1);
  const auto poses = drive(line(0, 0, 0.2, 30.0), 1, 0.15);
  const ReferenceTrajectory t = record(poses, {}, {}, rng);
  EXPECT_EQ(t.size(), poses.size());
}

TEST(Recorder, NoiseDoesNotFlipTheDirection) {
  WILN_SEEDED_RNG();
  // 10 Hz, slow (0.3 m/s: 3 cm steps) with 2 cm position noise: consecutive scans often appear to move
  // backwards, which must not split the path.
  const auto poses = drive(concat(line(0, 0, 0, 15.0, 0.01), arc(15, 0, 0, 8.0, false, 10.0, 0.01)), 1, 0.03);
  const ReferenceTrajectory t = record(poses, {}, {0.02, 0.005}, rng);
  EXPECT_EQ(count_segments(t), 1);
  for (const auto& r : t) EXPECT_EQ(r.direction, 1);
  EXPECT_GT(ReferencePath(t).length(), 24.0);
}

TEST(Recorder, SplitsWhereTheDrivingDirectionFlips) {
  WILN_SEEDED_RNG();
  // Forwards 8 m east, then backwards 5 m along a curve (the robot keeps facing roughly east).
  auto fwd = line(0, 0, 0, 8.0, 0.01);
  // Backwards: travel direction west-ish, curving; robot yaw = travel + π.
  auto back = arc(8, 0, kPi, 6.0, true, 5.0, 0.01);
  std::vector<Pose2D> poses = drive(fwd, 1, 0.1);
  append_poses(poses, drive(back, -1, 0.1));
  const ReferenceTrajectory t = record(poses, {}, {0.01, 0.003}, rng);
  ASSERT_EQ(count_segments(t), 2);
  std::size_t k = 0;
  while (t[k].segment == t.front().segment) ++k;
  EXPECT_EQ(t.front().direction, 1);
  EXPECT_EQ(t.back().direction, -1);
  // The new segment starts where the robot turned back (8, 0), within the noise.
  EXPECT_NEAR(t[k].pose.translation().x(), 8.0, 0.05);
  EXPECT_NEAR(t[k - 1].pose.translation().x(), 8.0, 0.1);
  // No pose of the backwards part was recorded as forwards, and vice versa.
  for (std::size_t i = 0; i < k; ++i) EXPECT_LT(t[i].pose.translation().y(), 0.05);
  // The path is followable: ReferencePath accepts the direction tags.
  const ReferencePath p(t);
  EXPECT_EQ(p.segments().size(), 2u);
  EXPECT_NEAR(p.length(), 13.0, 0.3);
}

TEST(Recorder, ALocalizationJumpBackwardsIsNotAReversal) {
  // Forwards at 1 m/s, 10 Hz; one scan localized 0.4 m behind (an ICP jump, §6.1), then back on track.
  std::mt19937_64 rng(6);
  std::vector<Pose2D> poses = drive(line(0, 0, 0, 12.0, 0.01), 1, 0.1);
  poses[60].x -= 0.4;
  const ReferenceTrajectory t = record(poses, {}, {}, rng);
  EXPECT_EQ(count_segments(t), 1);
  for (const auto& r : t) EXPECT_EQ(r.direction, 1);
  // With a single pose as evidence the same jump would split the path: the setting is what protects it.
  RecorderConfig eager;
  eager.direction_flip_poses = 1;
  EXPECT_GT(count_segments(record(poses, eager, {}, rng)), 1);
}

TEST(Recorder, APersistentCorrectionBackwardsAt100HzIsNotAReversal) {
  // The teach records at the prior's 100 Hz. Forwards at 1.25 m/s; after 5 s an accepted ICP correction moves
  // the map poses 0.45 m back for good (ramped over one sweep interval, as the teach interpolates corrections).
  // On the map poses alone that is 0.25 m back in far more than 3 consecutive poses; the odometry poses, which
  // the correction does not move, show the robot never stopped driving forwards.
  const double v = 1.25, rate = 100.0;
  auto run = [&](bool with_odometry, double back_from, double back_until) {
    ReferencePathRecorder rec;
    for (int i = 0; i <= 1200; ++i) {
      const double t = 100.0 + i / rate, x = v * i / rate;
      // Odometry: forwards at v, except between back_from and back_until (s) where it really drives back.
      double xo = x;
      if (t - 100.0 > back_from) xo = v * back_from - v * (std::min(t - 100.0, back_until) - back_from) +
                                      std::max(0.0, t - 100.0 - back_until) * v;
      const double ramp = std::clamp((t - 105.0) / 0.1, 0.0, 1.0);  // the correction, 0 → −0.45 m
      const Isometry3 odometry = from_xyz_rpy(xo, 0, 0.3, 0, 0, 0);
      const Isometry3 map = from_xyz_rpy(xo - 0.45 * ramp, 0, 0.3, 0, 0, 0);
      rec.add(t, map, with_odometry ? &odometry : nullptr);
    }
    return rec.finish();
  };
  const ReferenceTrajectory t = run(true, 1e9, 1e9);
  EXPECT_EQ(count_segments(t), 1);
  for (const auto& r : t) EXPECT_EQ(r.direction, 1);
  // Poses stay ahead of each other: the 0.45 m behind the last kept pose are not recorded until passed.
  for (std::size_t i = 1; i < t.size(); ++i)
    EXPECT_GT(t[i].pose.translation().x(), t[i - 1].pose.translation().x());
  // Without the odometry poses the same correction reverses the path twice (what the teach did before).
  EXPECT_GE(count_segments(run(false, 1e9, 1e9)), 3);
  // A real reversal (the odometry drives back from 8 s to 10 s: 2.5 m) still splits, at the turning point.
  const ReferenceTrajectory r = run(true, 8.0, 10.0);
  ASSERT_EQ(count_segments(r), 3);
  std::size_t k = 0;
  while (r[k].segment == r.front().segment) ++k;
  EXPECT_EQ(r[k].direction, -1);
  EXPECT_NEAR(r[k].pose.translation().x(), v * 8.0 - 0.45, 0.02);
}

TEST(Recorder, OdometryVetoesOnlyWhereItIsGiven) {
  // A correction 0.45 m back while the robot stands still (odometry given: it did not move) is no reversal;
  // IMU-only poses (no odometry) still decide the direction and split real reversals on the map poses alone.
  auto run = [](bool odometry_known, bool drive_back) {
    ReferencePathRecorder rec;
    for (int i = 0; i <= 1500; ++i) {
      const double t = i / 100.0;
      // Forwards 5 m in 4 s, stand 3 s (a correction 0.45 m back at 5 s), then forwards 4 m, or back 3 m.
      double x = std::min(t, 4.0) * 1.25;
      if (t > 7.0) x += (drive_back ? -1.0 : 1.0) * std::min(t - 7.0, 3.0);
      const double corr = t > 5.0 ? -0.45 : 0.0;
      const Isometry3 odo = from_xyz_rpy(x, 0, 0, 0, 0, 0);
      rec.add(t, from_xyz_rpy(x + corr, 0, 0, 0, 0, 0), odometry_known ? &odo : nullptr);
    }
    return rec.finish();
  };
  EXPECT_EQ(count_segments(run(true, false)), 1);
  EXPECT_EQ(count_segments(run(true, true)), 2);
  // Without odometry the standing correction is a (short) reversal, as the map poses show it ...
  EXPECT_GE(count_segments(run(false, false)), 2);
  // ... and a real reversal is found on the map poses alone (the IMU-only teach).
  const ReferenceTrajectory imu_only = run(false, true);
  EXPECT_GE(count_segments(imu_only), 2);
  EXPECT_EQ(imu_only.back().direction, -1);
  EXPECT_NEAR(imu_only.back().pose.translation().x(), 5.0 - 0.45 - 3.0, 0.06);
}

TEST(Recorder, RejectsANonFiniteOdometryPose) {
  ReferencePathRecorder b;
  const Isometry3 ok = from_xyz_rpy(0, 0, 0, 0, 0, 0);
  b.add(1.0, ok, &ok);
  Isometry3 bad = Isometry3::Identity();
  bad.translation().x() = std::nan("");
  EXPECT_THROW(b.add(1.1, from_xyz_rpy(0.1, 0, 0, 0, 0, 0), &bad), Error);
  b.add(1.2, from_xyz_rpy(0.2, 0, 0, 0, 0, 0));  // a pose without odometry may follow
}

TEST(Recorder, StartsBackwardsWithoutAOnePoseSegment) {
  std::mt19937_64 rng(3);
  const ReferenceTrajectory t = record(drive(line(0, 0, kPi, 5.0, 0.01), -1, 0.05), {}, {}, rng);
  EXPECT_EQ(count_segments(t), 1);
  EXPECT_EQ(t.front().direction, -1);
  EXPECT_NEAR(t.front().pose.translation().x(), 0.0, 1e-9);
}

TEST(Recorder, ShortCorrectionBackwardsLeavesNoZigZag) {
  // Forwards 5 m, back 0.15 m (below the flip distance), forwards again 5 m: one forward segment whose poses
  // advance monotonically.
  std::mt19937_64 rng(4);
  std::vector<Pose2D> poses = drive(line(0, 0, 0, 5.0, 0.01), 1, 0.02);
  append_poses(poses, drive(line(5.0, 0, kPi, 0.15, 0.01), -1, 0.02));
  append_poses(poses, drive(line(4.85, 0, 0, 5.15, 0.01), 1, 0.02));
  const ReferenceTrajectory t = record(poses, {}, {}, rng);
  EXPECT_EQ(count_segments(t), 1);
  for (std::size_t i = 1; i < t.size(); ++i)
    EXPECT_GT(t[i].pose.translation().x(), t[i - 1].pose.translation().x() + 0.049);
}

TEST(Recorder, SplitsAtInPlaceTurns) {
  WILN_SEEDED_RNG();
  // Path C's turnaround: out 6 m east, spin 180° on the spot, back 6 m west.
  std::vector<Pose2D> poses = drive(line(0, 0, 0, 6.0, 0.01), 1, 0.1);
  append_poses(poses, spin(6.0, 0.0, 0.0, kPi, 0.05));
  append_poses(poses, drive(line(6.0, 0, kPi, 6.0, 0.01), 1, 0.1));
  const ReferenceTrajectory t = record(poses, {}, {0.005, 0.003}, rng);
  ASSERT_EQ(count_segments(t), 2);
  std::size_t k = 0;
  while (t[k].segment == t.front().segment) ++k;
  EXPECT_EQ(t[k].direction, 1);
  EXPECT_NEAR(wrap_angle(yaw_of(t[k - 1].pose.linear())), 0.0, 0.05);
  EXPECT_NEAR(std::abs(wrap_angle(yaw_of(t[k].pose.linear()))), kPi, 0.3);
  // No pose taken mid-turn survives in either segment.
  for (const auto& r : t) {
    const double y = std::abs(wrap_angle(yaw_of(r.pose.linear())));
    EXPECT_TRUE(y < 0.3 || y > kPi - 0.3) << y;
  }
  EXPECT_NO_THROW(ReferencePath p(t));
}

TEST(Recorder, ATurnOnTheSpotAtTheEndLeavesNoOnePoseSegment) {
  // Out 6 m east, then the operator turns the robot round on the spot and stops (drifting a few cm): a last
  // segment of one pose could never be passed by a repeat.
  std::mt19937_64 rng(8);
  std::vector<Pose2D> poses = drive(line(0, 0, 0, 6.0, 0.01), 1, 0.1);
  append_poses(poses, spin(6.0, 0.0, 0.0, kPi, 0.05));
  auto tail = spin(6.0, 0.0, kPi, kPi + 0.01, 0.005);
  for (auto& p : tail) p.x -= 0.08;  // 8 cm on in the new heading: a pose after the turn is kept
  append_poses(poses, tail);
  const ReferenceTrajectory t = record(poses, {}, {}, rng);
  ASSERT_GE(t.size(), 2u);
  EXPECT_EQ(count_segments(t), 1);
  EXPECT_NEAR(t.back().pose.translation().x(), 6.0, 0.11);
  EXPECT_NEAR(wrap_angle(yaw_of(t.back().pose.linear())), 0.0, 0.05);
  EXPECT_NO_THROW(ReferencePath p(t));
  // Driving on after that turn does start a second segment there (the turn was seen).
  append_poses(poses, drive(line(5.9, 0, kPi, 1.0, 0.01), 1, 0.1));
  const ReferenceTrajectory on = record(poses, {}, {}, rng);
  ASSERT_EQ(count_segments(on), 2);
  EXPECT_GE(std::count_if(on.begin(), on.end(), [&](const ReferencePose& r) { return r.segment == on.back().segment; }),
            5);
}

TEST(Recorder, TurnAtTheStartRestartsThePath) {
  std::mt19937_64 rng(5);
  std::vector<Pose2D> poses = spin(0, 0, 0, kPi / 2, 0.05);
  append_poses(poses, drive(line(0, 0, kPi / 2, 4.0, 0.01), 1, 0.1));
  const ReferenceTrajectory t = record(poses, {}, {}, rng);
  EXPECT_EQ(count_segments(t), 1);
  EXPECT_NEAR(yaw_of(t.front().pose.linear()), kPi / 2, 0.05);
}

TEST(Recorder, SmoothingReducesPositionNoise) {
  WILN_SEEDED_RNG();
  const auto poses = drive(line(0, 0, 0, 30.0, 0.01), 1, 0.1);
  auto rms_y = [](const ReferenceTrajectory& t) {
    double s = 0;
    int n = 0;
    for (std::size_t i = 10; i + 10 < t.size(); ++i, ++n) s += std::pow(t[i].pose.translation().y(), 2);
    return std::sqrt(s / n);
  };
  const std::uint64_t seed = rng();
  std::mt19937_64 r1(seed), r2(seed);
  RecorderConfig smooth;
  smooth.smoothing_half_window = 5;
  const ReferenceTrajectory raw = record(poses, {}, {0.02, 0.0}, r1);
  const ReferenceTrajectory avg = record(poses, smooth, {0.02, 0.0}, r2);
  ASSERT_EQ(raw.size(), avg.size());
  // Independent noise averages down by √11 ≈ 3.3 in the interior; ask for 2.5.
  EXPECT_LT(rms_y(avg), rms_y(raw) / 2.5) << rms_y(raw) << " " << rms_y(avg);
  // Segment ends are not moved.
  EXPECT_EQ(raw.front().pose.translation(), avg.front().pose.translation());
  EXPECT_EQ(raw.back().pose.translation(), avg.back().pose.translation());
}

TEST(Recorder, RejectsBadInput) {
  ReferencePathRecorder r;
  EXPECT_THROW(r.add(std::nan(""), Isometry3::Identity()), Error);
  Isometry3 bad = Isometry3::Identity();
  bad.translation().x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(r.add(0.0, bad), Error);
  Isometry3 scaled = Isometry3::Identity();
  scaled.linear() *= 2.0;
  EXPECT_THROW(r.add(0.0, scaled), Error);
  r.add(1.0, Isometry3::Identity());
  try {
    r.add(1.0, Isometry3::Identity());
    FAIL() << "a repeated time must be rejected";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not after the previous"), std::string::npos);
  }
  EXPECT_THROW(r.add(0.5, Isometry3::Identity()), Error);
  // Nothing moved: no path.
  r.add(2.0, Isometry3::Identity());
  try {
    r.finish();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("did not move"), std::string::npos);
  }
  EXPECT_THROW(ReferencePathRecorder().finish(), Error);  // nothing at all
  RecorderConfig c;
  c.d_ref = 0;
  EXPECT_THROW(ReferencePathRecorder{c}, Error);
}

TEST(Recorder, ConfigIsStrictAndThePartFileHoldsTheDefaults) {
  const auto root = config::load_string("teach: {d_ref: 0.1, smoothing_half_window: 3, turn_yaw: 0.6}\n");
  const RecorderConfig c = read_recorder_config(config::Section(root["teach"], "teach"));
  EXPECT_DOUBLE_EQ(c.d_ref, 0.1);
  EXPECT_EQ(c.smoothing_half_window, 3);
  EXPECT_DOUBLE_EQ(c.turn_yaw, 0.6);
  const auto bad = config::load_string("teach: {dref: 0.1}\n");
  try {
    read_recorder_config(config::Section(bad["teach"], "teach"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("teach.dref"), std::string::npos) << e.what();
  }
  // The shipped config/wiln.yaml's teach section (it also holds the teach localization checks, read elsewhere).
  const auto part = config::load_file((wiln::test::source_dir() / "config" / "wiln.yaml").string());
  config::Section teach(part["teach"], "teach");
  RecorderConfig f;
  read_recorder_keys(teach, f);
  const RecorderConfig d;
  EXPECT_EQ(f.d_ref, d.d_ref);
  EXPECT_EQ(f.d_ref, 0.05);  // Table 1
  EXPECT_EQ(f.direction_flip_distance, d.direction_flip_distance);
  EXPECT_EQ(f.direction_flip_poses, d.direction_flip_poses);
  EXPECT_EQ(f.turn_yaw, d.turn_yaw);
  EXPECT_EQ(f.turn_max_translation, d.turn_max_translation);
  EXPECT_EQ(f.smoothing_half_window, d.smoothing_half_window);
}

// The prior on real IMU + wheel data: BorealTC (Husky A200 on asphalt, ice, snow, sandy loam; 100 Hz IMU,
// ≈ 6.5 Hz wheel speeds). No pose ground truth: what can be checked is the robot standing still (wheels at
// zero, gyro quiet) — roll/pitch must hold and the yaw drift is measured — and, while driving, that the
// filter's tilt agrees with the accelerometer's long-term gravity direction.
//
// Finding (measured, not assumed): none of the BorealTC runs starts stationary — every file starts with
// the robot already driving or turning (ICE/imu_04 turns at 0.19 rad/s from its first sample). The only
// standstill long enough to use is in the middle of SNOW/imu_00 (wheels at zero 14.0–17.7 s, parked on a
// 21° slope); ICE/04 and SNOW/05 stop for < 0.8 s with the body still rocking. The filter is started there
// ("a stationary start"), and the moving starts are checked to be detected as such (no gyro bias taken).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "test_support.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/prior/offline.hpp"

using namespace wiln;
using namespace wiln::prior;

namespace {
constexpr double kDeg = M_PI / 180.0;

struct Run {
  std::string terrain, file;
  std::vector<ImuSample> imu;
  WheelData wheels;
};

std::vector<Run> borealtc_runs(const std::filesystem::path& dir) {
  const std::vector<std::pair<std::string, std::string>> files = {
      {"ASPHALT", "00"}, {"ICE", "02"}, {"ICE", "04"}, {"SANDY_LOAM", "04"}, {"SNOW", "00"}, {"SNOW", "05"}};
  std::vector<Run> runs;
  for (const auto& [terrain, n] : files) {
    Run r;
    r.terrain = terrain;
    r.file = terrain + "/imu_" + n + ".csv";
    r.imu = read_imu_csv(dir / terrain / ("imu_" + n + ".csv"));
    r.wheels = read_wheels_csv(dir / terrain / ("pro_" + n + ".csv"));
    runs.push_back(std::move(r));
  }
  return runs;
}

// Maximal runs of IMU samples with both wheels at zero (held from the last wheel sample) and ‖ω‖ < 0.03 rad/s,
// less 0.3 s at the start (the body still rocks on its suspension after braking: SNOW/00 pitches 3° in
// its first 0.2 s of standstill) and 0.2 s at the end (the wheel report lags the motor).
std::vector<std::pair<std::size_t, std::size_t>> stationary_segments(const Run& r, double min_duration) {
  std::vector<std::pair<std::size_t, std::size_t>> segs;
  std::size_t w = 0, begin = 0;
  bool in = false;
  for (std::size_t i = 0; i <= r.imu.size(); ++i) {
    bool still = false;
    if (i < r.imu.size()) {
      while (w + 1 < r.wheels.wheels.size() && r.wheels.wheels[w + 1].t <= r.imu[i].t) ++w;
      const auto& ws = r.wheels.wheels[w];
      still = ws.t <= r.imu[i].t && ws.left == 0 && ws.right == 0 && r.imu[i].gyro.norm() < 0.03;
    }
    if (still && !in) begin = i;
    if (!still && in) {
      std::size_t b = begin, e = i;
      while (b < e && r.imu[b].t < r.imu[begin].t + 0.3) ++b;
      while (e > b && r.imu[e - 1].t > r.imu[i - 1].t - 0.2) --e;
      if (e > b + 20 && r.imu[e - 1].t - r.imu[b].t >= min_duration) segs.emplace_back(b, e);
    }
    in = still;
  }
  return segs;
}
}  // namespace

TEST(PriorRealData, StationaryStretchesHoldRollPitchAndYawDriftIsMeasured) {
  WILN_REQUIRE_DATA("borealtc");
  const auto runs = borealtc_runs(data_path_);
  int segments = 0;
  double longest = 0;
  for (const auto& r : runs) {
    const auto segs = stationary_segments(r, 0.25);
    if (segs.empty()) std::cout << "[ measured ] " << r.file << ": no stationary stretch >= 0.25 s (after trimming)\n";
    for (const auto& [b, e] : segs) {
      const std::span<const ImuSample> seg(r.imu.data() + b, e - b);
      const double duration = seg.back().t - seg.front().t;
      // Reference attitude: the mean gravity direction of the whole stretch (the robot is not moving).
      Eigen::Vector3d a = Eigen::Vector3d::Zero();
      for (const auto& s : seg) a += s.accel;
      const Eigen::Vector3d rp_ref = rpy_of(MadgwickFilter::attitude_from_gravity(a).toRotationMatrix());
      for (bool bias : {true, false}) {
        MadgwickOptions o;
        o.estimate_gyro_bias = bias;
        MadgwickFilter f(o);
        const bool still = f.initialize(seg.subspan(0, 20));
        EXPECT_TRUE(still) << r.file << " at " << seg.front().t << " s";
        double worst_rp = 0;
        for (std::size_t i = 1; i < seg.size(); ++i) {
          f.update(seg[i]);
          const Eigen::Vector3d rpy = rpy_of(f.orientation().toRotationMatrix());
          worst_rp = std::max({worst_rp, std::abs(rpy.x() - rp_ref.x()), std::abs(rpy.y() - rp_ref.y())});
        }
        const double yaw = rpy_of(f.orientation().toRotationMatrix()).z();
        std::cout << "[ measured ] " << r.file << " still " << seg.front().t << "-" << seg.back().t << " s ("
                  << duration << " s), gyro bias " << (bias ? "estimated" : "not estimated")
                  << ": max roll/pitch deviation " << worst_rp / kDeg << " deg, yaw drift " << yaw / kDeg << " deg ("
                  << yaw / kDeg / duration << " deg/s)\n";
        ::testing::Test::RecordProperty(r.terrain + "_yaw_drift_deg_per_s_bias" + (bias ? "1" : "0"),
                                        std::to_string(yaw / kDeg / duration));
        EXPECT_LT(worst_rp, 0.5 * kDeg) << r.file;
        EXPECT_LT(std::abs(yaw) / duration, 0.5 * kDeg) << r.file;  // < 0.5°/s: a MEMS gyro, not a fault
      }
      ++segments;
      longest = std::max(longest, duration);
    }
  }
  EXPECT_GE(segments, 1);
  EXPECT_GT(longest, 3.0);  // SNOW/00's stop at 14.0–17.7 s (3.2 s after trimming)
}

TEST(PriorRealData, MovingStartsAreDetectedAndNoBiasIsTakenFromThem) {
  WILN_REQUIRE_DATA("borealtc");
  for (const auto& r : borealtc_runs(data_path_)) {
    Warnings quiet([](const std::string&) {});
    const PriorIntegrator integ = run_prior(r.imu, r.wheels, {}, &quiet);
    EXPECT_FALSE(integ.stationary_start()) << r.file;
    EXPECT_EQ(integ.filter().gyro_bias(), Eigen::Vector3d::Zero()) << r.file;
  }
}

TEST(PriorRealData, WholeRunsTiltAgreesWithGravityAndNothingIsLost) {
  WILN_REQUIRE_DATA("borealtc");
  // These runs start moving, so no gyro bias is estimated (test above) and the steady tilt error is about
  // bias / β: with wiln's default β = 0.02 (chosen for robots that start at rest, config/wiln.yaml) up to
  // 1.6° here, so they use imu_filter_madgwick's 0.1, as docs/prior.md advises for moving starts. (The
  // reference, a 2 s mean of the specific force, shares the filter's linear-acceleration bias: it checks
  // agreement, it cannot rank gains; the simulator's ground truth does.)
  IntegratorOptions moving_start;
  moving_start.madgwick.gain = 0.1;
  for (const auto& r : borealtc_runs(data_path_)) {
    Warnings quiet([](const std::string&) {});
    const PriorIntegrator integ = run_prior(r.imu, r.wheels, moving_start, &quiet);
    const auto& traj = integ.trajectory();
    ASSERT_EQ(traj.size(), r.imu.size()) << r.file;  // one pose per IMU sample, none rejected
    for (const auto& p : traj.poses()) ASSERT_TRUE(p.p.allFinite() && p.q.coeffs().allFinite()) << r.file;
    // Tilt of the filter vs the mean specific force over 2 s windows (driving accelerations average out).
    std::vector<double> diffs;
    for (std::size_t b = 0; b + 200 <= r.imu.size(); b += 200) {
      Eigen::Vector3d up_imu = Eigen::Vector3d::Zero(), up_est = Eigen::Vector3d::Zero();
      for (std::size_t i = b; i < b + 200; ++i) {
        up_imu += r.imu[i].accel.normalized();
        up_est += traj.poses()[i].q.conjugate() * Eigen::Vector3d::UnitZ();
      }
      diffs.push_back(std::acos(std::clamp(up_imu.normalized().dot(up_est.normalized()), -1.0, 1.0)));
    }
    std::sort(diffs.begin(), diffs.end());
    const double median = diffs[diffs.size() / 2], worst = diffs.back();
    const Eigen::Vector3d end = traj.at(traj.end_time()).translation();
    double heading = 0;
    for (std::size_t i = 1; i < traj.size(); ++i)
      heading += std::abs(rotation_angle((traj.poses()[i - 1].q.conjugate() * traj.poses()[i].q).toRotationMatrix()));
    std::cout << "[ measured ] " << r.file << ": " << traj.end_time() << " s, tilt vs 2 s gravity: median "
              << median / kDeg << " deg, worst " << worst / kDeg << " deg; accel correction skipped "
              << 100.0 * integ.filter().stats().accel_skipped / r.imu.size() << " %; path end (" << end.x() << ", "
              << end.y() << ", " << end.z() << ") m; total rotation " << heading / kDeg << " deg\n";
    // Effective skid-steer track width: least squares of (v_R − v_L) = B · ω_z(gyro) over wheel samples
    // while turning (|ω| > 0.1 rad/s). The geometric Husky track is 0.555 m; slip makes B larger.
    double num = 0, den = 0;
    std::size_t k = 0, turning = 0;
    for (const auto& w : r.wheels.wheels) {
      while (k + 1 < r.imu.size() && r.imu[k].t < w.t) ++k;
      const double wz = r.imu[k].gyro.z();
      if (std::abs(wz) < 0.1) continue;
      num += (w.right - w.left) * wz;
      den += wz * wz;
      ++turning;
    }
    if (den > 0)
      std::cout << "[ measured ] " << r.file << ": effective track width " << num / den << " m from " << turning
                << " turning wheel samples\n";
    if (turning >= 50) {
      EXPECT_GT(num / den, 0.5) << r.file;  // positive and at least the geometric track: wheels and gyro agree
      EXPECT_LT(num / den, 3.0) << r.file;  // on the turning direction and the m/s unit of velL/velR
    }
    EXPECT_LT(median, 1.0 * kDeg) << r.file;
    // Sustained accelerations on snow (wheel slip, braking) move the 2 s mean of the specific force itself.
    EXPECT_LT(worst, 8.0 * kDeg) << r.file;
  }
}

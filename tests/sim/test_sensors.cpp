// IMU and wheel encoders integrate back to the ground-truth motion within their noise; same seed → same
// streams; the noise magnitudes match the real Husky on snow (borealtc).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "test_support.hpp"
#include "wiln/sim/simulator.hpp"

namespace wiln::sim {
namespace {

struct Recorded {
  std::vector<ImuSample> imu;
  std::vector<WheelSample> wheels;
  std::vector<GroundTruth> truth;
  std::vector<PointCloud> sweeps;
};

Recorded run(const World& w, const SimConfig& c, std::uint64_t seed, Command cmd, double seconds,
        std::shared_ptr<const Scene> scene = nullptr) {
  Simulator sim(w, c, seed, std::move(scene));
  sim.reset(0, 0, 0);
  Recorded r;
  for (double t = 0; t < seconds - 1e-9; t += 0.05) {
    auto out = sim.step(0.05, cmd);
    r.imu.insert(r.imu.end(), out.imu.begin(), out.imu.end());
    r.wheels.insert(r.wheels.end(), out.wheels.begin(), out.wheels.end());
    r.truth.insert(r.truth.end(), out.truth.begin(), out.truth.end());
    for (auto& s : out.sweeps) r.sweeps.push_back(std::move(s));
  }
  return r;
}

SimConfig quiet_config() {
  SimConfig c;
  c.gnss.enabled = false;
  c.vehicle.slip_noise = 0;
  return c;
}

TEST(SimSensors, GyroIntegratesToGroundTruthYaw) {
  const World w = flat_world(150);
  const Recorded r = run(w, quiet_config(), 11, {1.0, 0.3}, 20.0);
  ASSERT_NEAR(r.imu.size(), 2000, 2);
  double yaw = 0;
  for (const auto& s : r.imu) yaw += s.gyro.z() * 0.01;
  // The turn-on bias (σ 0.002 rad/s) over 20 s and white noise bound the error.
  double truth = 0;
  for (size_t k = 1; k < r.truth.size(); ++k)
    truth += std::remainder(yaw_of(r.truth[k].pose.linear()) - yaw_of(r.truth[k - 1].pose.linear()), 2 * M_PI);
  EXPECT_GT(std::abs(truth), 3.0);  // it did turn (slip: less than 0.3 × 20)
  EXPECT_NEAR(yaw, truth, 0.15);
}

TEST(SimSensors, AccelerometerIntegratesToGroundTruthVelocity) {
  SimConfig c = quiet_config();
  c.imu.vibration_accel = c.imu.vibration_gyro = {0, 0, 0};
  c.imu.accel_bias_init = 0;
  World w = flat_world(150);
  for (int j = 0; j < w.bare.ny(); ++j)  // a gentle slope, so gravity leaks into x if frames are wrong
    for (int i = 0; i < w.bare.nx(); ++i) w.bare.at(i, j) = static_cast<float>(0.05 * w.bare.node(i, j).x());
  w.finalize();
  const Recorded r = run(w, c, 12, {1.5, 0.1}, 10.0);
  // World-frame velocity from specific force rotated by the true attitude, plus gravity.
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  const Isometry3 T_bi = parse_xyz_rpy(c.imu.extrinsic);
  size_t k = 0;
  for (const auto& s : r.imu) {
    while (k + 1 < r.truth.size() && r.truth[k].t < s.t - 1e-9) ++k;
    const Eigen::Matrix3d R = (r.truth[k].pose * T_bi).linear();
    v += (R * s.accel + Eigen::Vector3d(0, 0, -c.imu.gravity)) * 0.01;
  }
  const auto& last = r.truth.back();
  const Eigen::Vector3d v_true = last.pose.linear() * Eigen::Vector3d(last.v, last.v_lateral, 0);
  EXPECT_LT((v.head<2>() - v_true.head<2>()).norm(), 0.15) << v.transpose() << " vs " << v_true.transpose();
}

TEST(SimSensors, EncodersIntegrateToDistanceAndOverestimateTurns) {
  const World w = flat_world(150);
  SimConfig c = quiet_config();
  const Recorded straight = run(w, c, 13, {1.2, 0.0}, 15.0);
  ASSERT_NEAR(straight.wheels.size(), 60, 1);  // 4 Hz
  double dist = 0, prev = 0;
  for (const auto& s : straight.wheels) {
    dist += 0.5 * (s.left + s.right) * (s.t - prev);
    prev = s.t;
  }
  const Eigen::Vector3d end = straight.truth.back().pose.translation();
  EXPECT_NEAR(dist, end.head<2>().norm(), 0.03 * end.head<2>().norm());  // scale error 1 %, quantisation
  // In a turn the tracks' kinematic yaw exceeds the true yaw (skid-steer slip, §5.4).
  const Recorded turn = run(w, c, 13, {1.0, 0.8}, 8.0);
  double yaw_enc = 0;
  prev = 0;
  for (const auto& s : turn.wheels) {
    yaw_enc += (s.right - s.left) / c.vehicle.track_width * (s.t - prev);
    prev = s.t;
  }
  double yaw_true = 0;
  for (size_t k = 1; k < turn.truth.size(); ++k) yaw_true += turn.truth[k].omega * (turn.truth[k].t - turn.truth[k - 1].t);
  EXPECT_GT(yaw_enc, 1.15 * yaw_true);
}

TEST(SimSensors, SameSeedSameStreams) {
  World w = flat_world(60);
  Tree t;
  t.position = Eigen::Vector2d(8, 3);
  t.trunk_radius = 0.3f;
  t.height = 10;
  w.trees.push_back(t);
  add_cylinder(w.trunks, Eigen::Vector3d(8, 3, 0), 0.3, 10, 8);
  w.finalize();
  SimConfig c;
  c.weather.precipitation = "snowfall";
  const auto scene = std::make_shared<const Scene>(w);
  const Recorded a = run(w, c, 21, {1.0, 0.2}, 1.0, scene), b = run(w, c, 21, {1.0, 0.2}, 1.0, scene);
  const Recorded other = run(w, c, 22, {1.0, 0.2}, 1.0, scene);
  ASSERT_EQ(a.sweeps.size(), 10u);
  ASSERT_EQ(a.sweeps.size(), b.sweeps.size());
  for (size_t k = 0; k < a.sweeps.size(); ++k) {
    ASSERT_EQ(a.sweeps[k].size(), b.sweeps[k].size());
    EXPECT_EQ(0, std::memcmp(a.sweeps[k].points().data(), b.sweeps[k].points().data(),
                             sizeof(float) * 3 * a.sweeps[k].size()));
  }
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (size_t k = 0; k < a.imu.size(); ++k) EXPECT_EQ(a.imu[k].accel, b.imu[k].accel);
  EXPECT_NE(a.imu[5].accel, other.imu[5].accel);
}

TEST(SimSensors, GnssErrorGrowsUnderCanopy) {
  auto rms = [](double occlusion) {
    Gnss g(GnssConfig{}, 41);
    double sum = 0;
    int n = 0;
    for (double t = 0.01; t < 1800; t += 0.01)
      if (auto f = g.step(t, Eigen::Vector3d::Zero(), occlusion, 0.01)) sum += f->position.head<2>().squaredNorm(), ++n;
    EXPECT_NEAR(n, 1800 * 5, 2);  // 5 Hz
    return std::sqrt(sum / n);
  };
  const double open = rms(0.0), trail = rms(0.5);
  EXPECT_LT(open, 1.0);  // sub-metre in the open (§5.2)
  EXPECT_GT(trail, 2.0); // metres on a forest trail (Fig. 12)
  EXPECT_LT(trail, 8.0);
}

// First-difference standard deviation per axis (white-noise σ, insensitive to slow motion).
Eigen::Matrix<double, 6, 1> diff_sd(const std::vector<Eigen::Matrix<double, 6, 1>>& x) {
  Eigen::Matrix<double, 6, 1> s2 = Eigen::Matrix<double, 6, 1>::Zero();
  for (size_t k = 1; k < x.size(); ++k) s2 += (x[k] - x[k - 1]).cwiseAbs2() / 2.0;
  return (s2 / static_cast<double>(x.size() - 1)).cwiseSqrt();
}

std::vector<Eigen::Matrix<double, 6, 1>> read_imu_csv(const std::filesystem::path& p, double t0, double t1) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  std::vector<Eigen::Matrix<double, 6, 1>> out;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    double v[7];
    char comma;
    ss >> v[0];
    for (int k = 1; k < 7; ++k) ss >> comma >> v[k];
    if (v[0] < t0 || v[0] > t1) continue;
    Eigen::Matrix<double, 6, 1> s;
    s << v[1], v[2], v[3], v[4], v[5], v[6];
    out.push_back(s);
  }
  return out;
}

TEST(SimSensors, ImuNoiseMatchesBorealtcSnow) {
  WILN_REQUIRE_DATA("borealtc/SNOW/imu_00.csv");
  // borealtc SNOW run 00: the Husky stands still for t ∈ [14.0, 17.7] s (both wheel speeds 0 in pro_00.csv)
  // and drives at ≈ 0.2–0.5 m/s in [0, 13.8] s.
  const auto still = diff_sd(read_imu_csv(data_path_, 14.1, 17.6));
  const auto moving = diff_sd(read_imu_csv(data_path_, 0.5, 13.5));
  const World w = flat_world(100);
  SimConfig c = quiet_config();
  auto to6 = [](const std::vector<ImuSample>& s) {
    std::vector<Eigen::Matrix<double, 6, 1>> out;
    for (const auto& x : s) {
      Eigen::Matrix<double, 6, 1> v;
      v << x.gyro, x.accel;
      out.push_back(v);
    }
    return out;
  };
  const auto sim_still = diff_sd(to6(run(w, c, 31, {0, 0}, 5.0).imu));
  auto moving_run = run(w, c, 31, {0.4, 0.0}, 12.0).imu;
  moving_run.erase(moving_run.begin(), moving_run.begin() + 200);  // past the acceleration
  const auto sim_moving = diff_sd(to6(moving_run));
  const Eigen::IOFormat f(4, 0, " ", " ");
  std::printf("first-difference sd (gyro xyz rad/s, accel xyz m/s^2)\n  real still  %s\n  sim still   %s\n"
              "  real moving %s\n  sim moving  %s\n",
              [&] { std::ostringstream o; o << still.transpose().format(f); return o.str(); }().c_str(),
              [&] { std::ostringstream o; o << sim_still.transpose().format(f); return o.str(); }().c_str(),
              [&] { std::ostringstream o; o << moving.transpose().format(f); return o.str(); }().c_str(),
              [&] { std::ostringstream o; o << sim_moving.transpose().format(f); return o.str(); }().c_str());
  for (int k = 0; k < 6; ++k) {
    SCOPED_TRACE("axis " + std::to_string(k));
    // Standing still: one white-noise level for all axes (the real ones differ by up to 2×), so a factor 2.5.
    EXPECT_GT(sim_still[k], still[k] / 2.5);
    EXPECT_LT(sim_still[k], still[k] * 2.5);
    // Driving: vibration is calibrated per axis, so within 25 % (the sampling error of a 13 s window's σ
    // is ≈ 2 %; the rest is the true motion the two robots differ in).
    EXPECT_GT(sim_moving[k], moving[k] / 1.25);
    EXPECT_LT(sim_moving[k], moving[k] * 1.25);
  }
}

// A second run on one simulator: reset() starts every sensor's clock again (the wheels used to stay silent until
// the first run's end time).
TEST(SimSensors, ResetStartsEverySensorClockAgain) {
  const World w = flat_world(150);
  SimConfig c = quiet_config();
  c.gnss.enabled = true;
  Simulator sim(w, c, 21);
  sim.reset(0, 0, 0);
  for (int k = 0; k < 60; ++k) sim.step(0.05, {1.0, 0.0});
  sim.reset(-20, 0, 0);
  std::vector<WheelSample> wheels;
  std::vector<GnssFix> gnss;
  std::vector<ImuSample> imu;
  int sweeps = 0;
  for (int k = 0; k < 20; ++k) {
    auto out = sim.step(0.05, {1.0, 0.0});
    wheels.insert(wheels.end(), out.wheels.begin(), out.wheels.end());
    gnss.insert(gnss.end(), out.gnss.begin(), out.gnss.end());
    imu.insert(imu.end(), out.imu.begin(), out.imu.end());
    sweeps += static_cast<int>(out.sweeps.size());
  }
  EXPECT_NEAR(static_cast<double>(wheels.size()), c.wheels.rate_hz, 1.0);
  ASSERT_FALSE(wheels.empty());
  EXPECT_LE(wheels.front().t, 1.0 / c.wheels.rate_hz + 1e-9);
  EXPECT_NEAR(static_cast<double>(gnss.size()), c.gnss.rate_hz, 1.0);
  ASSERT_FALSE(gnss.empty());
  EXPECT_LE(gnss.front().t, 1.0 / c.gnss.rate_hz + 1e-9);
  EXPECT_NEAR(static_cast<double>(imu.size()), c.imu.rate_hz, 2.0);
  EXPECT_EQ(sweeps, 10);
}

// An operator repositioning the stopped robot: the IMU keeps its rate and phase across the jump and feels no
// acceleration from it (specific force stays gravity).
TEST(SimSensors, TeleportKeepsTheImuRateAndFeelsNoJump) {
  const World w = flat_world(150);
  SimConfig c = quiet_config();
  c.imu.vibration_accel = c.imu.vibration_gyro = {0, 0, 0};
  Simulator sim(w, c, 22);
  sim.reset(0, 0, 0);
  std::vector<ImuSample> before, after;
  for (int k = 0; k < 40; ++k) sim.step(0.05, {1.0, 0.0});
  for (int k = 0; k < 40; ++k) {  // brake to rest
    auto out = sim.step(0.05, {0.0, 0.0});
    before.insert(before.end(), out.imu.begin(), out.imu.end());
  }
  ASSERT_LT(std::abs(sim.vehicle().v), 0.01);
  sim.teleport(25, 10, 1.2);
  for (int k = 0; k < 20; ++k) {
    auto out = sim.step(0.05, {0.0, 0.0});
    after.insert(after.end(), out.imu.begin(), out.imu.end());
  }
  ASSERT_FALSE(before.empty());
  ASSERT_FALSE(after.empty());
  const double period = 1.0 / c.imu.rate_hz;
  EXPECT_NEAR(after.front().t - before.back().t, period, 1e-6) << "a sample was skipped or shifted at the jump";
  for (size_t k = 1; k < after.size(); ++k) EXPECT_NEAR(after[k].t - after[k - 1].t, period, 1e-6);
  // At rest before the jump (its last half second) and after it, the specific force differs from gravity by
  // the same noise and bias; a jump felt as motion is metres per second squared.
  auto worst = [&](const std::vector<ImuSample>& v, size_t from) {
    double w = 0;
    for (size_t k = from; k < v.size(); ++k) w = std::max(w, std::abs(v[k].accel.norm() - c.imu.gravity));
    return w;
  };
  const double at_rest = worst(before, before.size() - 50), jumped = worst(after, 0);
  std::printf("|f| - g at rest %.3f, after the teleport %.3f m/s^2\n", at_rest, jumped);
  EXPECT_LT(jumped, at_rest + 0.2) << "the jump was felt as an acceleration";
}

// Fixes are of the antenna (gnss.antenna in base_link), not of the footprint.
TEST(SimSensors, GnssFixesAreOfTheAntenna) {
  const World w = flat_world(150);
  SimConfig c = quiet_config();
  c.gnss.enabled = true;
  c.gnss.sigma_open = c.gnss.sigma_canopy = 0;  // no error: the fix is the antenna's true position
  c.gnss.antenna = {0.3, -0.2, 1.5};
  Simulator sim(w, c, 23);
  sim.reset(0, 0, 0.4);
  int checked = 0;
  for (int k = 0; k < 40; ++k) {
    auto out = sim.step(0.05, {1.0, 0.2});
    for (const auto& f : out.gnss)
      for (const auto& g : out.truth)
        if (std::abs(g.t - f.t) < 1e-9) {
          const Eigen::Vector3d expect = g.pose * Eigen::Vector3d(0.3, -0.2, 1.5);
          EXPECT_LT((f.position - expect).norm(), 1e-9) << f.position.transpose() << " vs " << expect.transpose();
          ++checked;
        }
  }
  EXPECT_GE(checked, 9);
}

}  // namespace
}  // namespace wiln::sim

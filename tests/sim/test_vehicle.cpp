// Vehicle: straight driving matches the command; skid-steer slip grows with |ω| and on snow (§5.4); the body
// follows the terrain; collisions stop it and are reported.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "wiln/sim/vehicle.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {
namespace {

double drive(Vehicle& veh, const World& w, Command cmd, double seconds, double dt = 0.01) {
  for (double t = 0; t < seconds; t += dt) veh.step(w, cmd, dt);
  return veh.state().omega;
}

TEST(SimVehicle, StraightDrivingMatchesCommand) {
  const World w = flat_world(100);
  Vehicle veh(VehicleConfig{}, 5);
  veh.reset(w, 0, 0, 0.3);
  drive(veh, w, {1.2, 0.0}, 10.0);
  const auto& s = veh.state();
  EXPECT_NEAR(s.v, 1.2, 0.05);
  EXPECT_NEAR(s.yaw, 0.3, 1e-9);  // no turn commanded, no turn made
  const double dist = std::hypot(s.x, s.y);
  // First-order response (τ = 0.25 s, ≤ 1 m/s²): distance ≈ v·(T − lag), lag ≈ 0.25–0.6 s.
  EXPECT_GT(dist, 1.2 * 9.3);
  EXPECT_LT(dist, 1.2 * 9.8);
  EXPECT_NEAR(std::atan2(s.y, s.x), 0.3, 1e-6);
}

TEST(SimVehicle, RandomSlipHasTheConfiguredSpreadWhateverThePhysicsStep) {
  // slip_noise is the 1σ of the slip factor (v = v_kin·(1 + 0.5·slip) on packed ground): at 2 %, the speed of a
  // robot driving straight at 1 m/s spreads by 1 % — at dt 0.01 s and at 0.001 s alike (before, the filter's
  // noise was not rescaled: 0.1 % at 0.01 s, less at finer steps).
  const World w = flat_world(400);
  for (const double dt : {0.01, 0.002}) {
    Vehicle veh(VehicleConfig{}, 9);
    veh.reset(w, -150, 0, 0);
    drive(veh, w, {1.0, 0.0}, 5.0, dt);
    double sum = 0, sum2 = 0;
    int n = 0;
    for (double t = 0; t < 250.0; t += dt) {
      veh.step(w, {1.0, 0.0}, dt);
      const double v = veh.state().v;
      sum += v;
      sum2 += v * v;
      ++n;
    }
    const double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
    std::printf("[ measured ] dt %.3f s: speed %.4f ± %.4f m/s\n", dt, mean, sd);
    EXPECT_NEAR(mean, 1.0, 0.005);
    EXPECT_NEAR(sd, 0.5 * VehicleConfig{}.slip_noise, 0.25 * 0.5 * VehicleConfig{}.slip_noise) << "dt " << dt;
  }
}

TEST(SimVehicle, AccelerationIsLimited) {
  const World w = flat_world(100);
  Vehicle veh(VehicleConfig{}, 5);
  veh.reset(w, 0, 0, 0);
  drive(veh, w, {3.0, 0.0}, 0.5);
  EXPECT_LT(veh.state().track_left, 0.5 * 1.0 + 0.02);  // max_accel = 1 m/s²
}

TEST(SimVehicle, SlipGrowsWithOmegaAndOnSnow) {
  World bare = flat_world(100);
  World snowy = flat_world(100);
  for (int j = 0; j < snowy.snow.ny(); ++j)
    for (int i = 0; i < snowy.snow.nx(); ++i) snowy.snow.at(i, j) = 0.4f;
  snowy.finalize();
  VehicleConfig vc;
  vc.slip_noise = 0;
  double prev_ratio = 1.01;
  for (double w_cmd : {0.2, 0.5, 1.0}) {
    Vehicle a(vc, 1), b(vc, 1);
    a.reset(bare, 0, 0, 0);
    b.reset(snowy, 0, 0, 0);
    const double wa = drive(a, bare, {1.0, w_cmd}, 6.0), wb = drive(b, snowy, {1.0, w_cmd}, 6.0);
    const double kin = (a.state().track_right - a.state().track_left) / vc.track_width;
    const double ratio = wa / kin;
    EXPECT_LT(ratio, prev_ratio) << "ω = " << w_cmd;  // the kinematic model overestimates turns more and more
    EXPECT_LT(wb, wa) << "snow must slip more";
    prev_ratio = ratio;
  }
  EXPECT_LT(prev_ratio, 0.8);  // at 1 rad/s the body turns ≥ 20 % less than the tracks say
}

TEST(SimVehicle, FollowsTerrainPitchAndHeight) {
  World w = flat_world(100);
  for (int j = 0; j < w.bare.ny(); ++j)
    for (int i = 0; i < w.bare.nx(); ++i) w.bare.at(i, j) = static_cast<float>(0.1 * w.bare.node(i, j).x());
  w.finalize();
  Vehicle veh(VehicleConfig{}, 5);
  veh.reset(w, 10, 0, 0);
  drive(veh, w, {1.0, 0.0}, 3.0);
  const auto& s = veh.state();
  EXPECT_NEAR(s.z, 0.1 * s.x, 0.02);
  EXPECT_NEAR(s.pitch, -std::atan(0.1), 0.005);  // nose up on a 10 % climb (REP 103: negative pitch)
  // The tracks' speed is along the surface: the 3-D distance covered is what the tracks turned, not √(1 + m²) of
  // it (the wheel encoders and the truth agree on a slope).
  Vehicle level(VehicleConfig{}, 5), climbing(VehicleConfig{}, 5);
  const World flat = flat_world(100);
  level.reset(flat, 10, 0, 0);
  climbing.reset(w, 10, 0, 0);
  const double z0 = climbing.state().z;
  drive(level, flat, {1.0, 0.0}, 3.0);
  drive(climbing, w, {1.0, 0.0}, 3.0);
  const double flat_3d = level.state().x - 10;
  const double slope_3d = std::hypot(climbing.state().x - 10, climbing.state().z - z0);
  EXPECT_NEAR(slope_3d, flat_3d, 0.001 * flat_3d);  // (it was 0.5 % long on this 10 % grade)
  EXPECT_NEAR(s.roll, 0.0, 1e-6);
}

TEST(SimVehicle, CollisionsAreDetectedAndStopTheVehicle) {
  World w = flat_world(100);
  Building wall;
  wall.name = "wall";
  wall.base = Eigen::Vector3d(10, 0, 0);
  wall.length = 1;
  wall.width = 10;
  wall.height = 2;
  w.buildings.push_back(wall);
  Tree t;
  t.position = Eigen::Vector2d(0, 10);
  t.trunk_radius = 0.2f;
  t.height = 10;
  w.trees.push_back(t);
  w.finalize();
  Vehicle veh(VehicleConfig{}, 5);
  veh.reset(w, 0, 0, 0);
  std::optional<std::string> hit;
  for (int k = 0; k < 2000 && !hit; ++k) hit = veh.step(w, {1.5, 0}, 0.01);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(*hit, "building wall");
  EXPECT_LT(veh.state().x, 9.5 - 2.13 / 2 + 0.05);
  EXPECT_EQ(veh.state().v, 0.0);
  veh.reset(w, 0, 0, M_PI / 2);
  hit.reset();
  for (int k = 0; k < 2000 && !hit; ++k) hit = veh.step(w, {1.5, 0}, 0.01);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(*hit, "tree 0");
}

}  // namespace
}  // namespace wiln::sim

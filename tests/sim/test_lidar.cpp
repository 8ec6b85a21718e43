// RS-32 geometry: beam layout, rings on a flat ground plane at the analytic ranges, a wall at a known
// distance, per-point times spanning one sweep, and the motion skew of a moving sensor.
#include <gtest/gtest.h>

#include <cmath>

#include "wiln/sim/lidar.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {
namespace {

Eigen::Matrix<double, 6, 1> no_body() {
  Eigen::Matrix<double, 6, 1> b;
  b << 0, 0, -100, 0, 0, -100;  // empty box far below
  return b;
}

LidarConfig config(double height, double noise) {
  LidarConfig c;
  c.extrinsic = "0 0 " + std::to_string(height) + " 0 0 0";
  c.range_noise = noise;
  c.self_mask = false;
  return c;
}

// Flat ground z = 0 over ±80 m, plus (optionally) a wall whose face is the plane x = wall_x.
std::vector<std::pair<Material, TriangleMesh>> scene_meshes(double wall_x) {
  auto meshes = flat_world(80.0).meshes();
  if (wall_x > 0) {
    TriangleMesh wall;
    add_box(wall, Eigen::Vector3d(wall_x + 0.25, 0, -1), 0.5, 40, 30, 0);
    meshes.emplace_back(Material::Wall, wall);
  }
  return meshes;
}

TEST(SimLidar, Rs32BeamLayout) {
  Lidar lidar(LidarConfig{}, 1, no_body());
  ASSERT_EQ(lidar.beams(), 32);
  EXPECT_EQ(lidar.columns(), 1800);  // 0.2° → 57 600 rays per sweep
  const auto& e = lidar.elevations();
  EXPECT_NEAR(e.front() * 180 / M_PI, -25.0, 1e-9);
  EXPECT_NEAR(e.back() * 180 / M_PI, 15.0, 1e-9);
  // Non-uniform: 0.33° spacing near the horizon, several degrees at the extremes.
  double near_h = 1e9, far_spacing = 0;
  for (size_t i = 1; i < e.size(); ++i) {
    const double d = (e[i] - e[i - 1]) * 180 / M_PI;
    if (std::abs(e[i]) < 0.05) near_h = std::min(near_h, d);
    far_spacing = std::max(far_spacing, d);
  }
  EXPECT_NEAR(near_h, 0.333, 0.01);
  EXPECT_GT(far_spacing, 4.0);
}

TEST(SimLidar, FlatGroundRingsAtAnalyticRanges) {
  const double h = 1.5;
  const Scene scene(scene_meshes(0));
  Lidar lidar(config(h, 0.0), 1, no_body());
  const PointCloud c = lidar.sweep(scene, 0.0, [](double) { return Isometry3::Identity(); });
  const auto& ring = c.descriptor(descriptor::kRing);
  const auto& el = lidar.elevations();
  std::vector<int> per_ring(32, 0);
  for (PointCloud::Index i = 0; i < c.size(); ++i) {
    const int b = static_cast<int>(ring(0, i));
    ASSERT_LT(el[b], 0) << "an upward beam hit flat ground";
    const double expected = h / std::sin(-el[b]);  // the ring's radius on the ground, as a slant range
    EXPECT_NEAR(c.point(i).norm(), expected, 2e-3 * expected + 1e-3) << "ring " << b;
    EXPECT_NEAR(c.point(i).z(), -h, 2e-3 * expected);
    ++per_ring[b];
  }
  for (int b = 0; b < 32; ++b) {
    const bool on_ground = el[b] < 0 && h / std::tan(-el[b]) < 75.0;  // inside the ±80 m plane all round
    if (on_ground) {
      EXPECT_EQ(per_ring[b], 1800) << "ring " << b;
    }
    if (el[b] >= 0) {
      EXPECT_EQ(per_ring[b], 0) << "ring " << b;
    }
  }
}

TEST(SimLidar, WallAtKnownDistanceWithNoise) {
  const Scene scene(scene_meshes(12.0));
  Lidar lidar(config(1.0, 0.02), 3, no_body());
  const PointCloud c = lidar.sweep(scene, 0.0, [](double) { return Isometry3::Identity(); });
  double sum = 0, sum2 = 0;
  int n = 0;
  for (PointCloud::Index i = 0; i < c.size(); ++i) {
    const Eigen::Vector3f p = c.point(i);
    if (std::abs(p.y()) > 3 || p.x() < 6 || p.z() < -0.5) continue;  // wall points straight ahead
    // Along the ray, range noise moves the point by σ; across x that is σ·cos(angle to the normal).
    sum += p.x();
    sum2 += p.x() * p.x();
    ++n;
  }
  ASSERT_GT(n, 500);
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 12.0, 0.005);
  EXPECT_NEAR(sd, 0.02, 0.004);  // the configured range noise
}

TEST(SimLidar, PointTimesSpanOneSweepInAzimuthOrder) {
  const Scene scene(scene_meshes(0));
  Lidar lidar(config(1.5, 0.0), 1, no_body());
  const PointCloud c = lidar.sweep(scene, 5.0, [](double) { return Isometry3::Identity(); });
  EXPECT_DOUBLE_EQ(c.stamp, 5.0);
  const auto& t = c.descriptor(descriptor::kTime);
  EXPECT_NEAR(t.minCoeff(), 0.0, 1e-9);
  EXPECT_NEAR(t.maxCoeff(), 0.1 - 0.1 / 1800, 1e-6);
  for (PointCloud::Index i = 0; i < c.size(); ++i) {
    // The sweep starts behind the sensor (azimuth π) and turns counter-clockwise once in 0.1 s.
    const double az = std::atan2(c.point(i).y(), c.point(i).x());
    const double expected = std::remainder(M_PI + 2 * M_PI * t(0, i) / 0.1, 2 * M_PI);
    EXPECT_NEAR(std::remainder(az - expected, 2 * M_PI), 0.0, 1e-4);
  }
}

TEST(SimLidar, MotionSkewsTheSweepByTheAnalyticAmount) {
  // Driving at v towards a wall: a point fired at time t sees the wall at x = D − v (t0 + t).
  const double D = 15.0, v = 2.0, t0 = 1.0;
  const Scene scene(scene_meshes(D));
  Lidar lidar(config(1.0, 0.0), 1, no_body());
  const PointCloud c = lidar.sweep(scene, t0, [v](double t) { return from_xyz_rpy(v * t, 0, 0, 0, 0, 0); });
  const auto& tt = c.descriptor(descriptor::kTime);
  int n = 0;
  double tmin = 1, tmax = 0;
  for (PointCloud::Index i = 0; i < c.size(); ++i) {
    const Eigen::Vector3f p = c.point(i);
    if (p.x() < 5 || std::abs(p.y()) > 6 || p.z() < -0.5) continue;
    EXPECT_NEAR(p.x(), D - v * (t0 + tt(0, i)), 1e-3);
    tmin = std::min(tmin, static_cast<double>(tt(0, i)));
    tmax = std::max(tmax, static_cast<double>(tt(0, i)));
    ++n;
  }
  ASSERT_GT(n, 300);
  // The wall's columns span a good part of the sweep: their skew, v·Δt, is centimetres — deskewing matters.
  EXPECT_GT(v * (tmax - tmin), 0.02);
}

TEST(SimLidar, SelfMaskHidesTheBody) {
  const Scene scene(scene_meshes(0));
  LidarConfig lc;  // default front mast extrinsic
  Eigen::Matrix<double, 6, 1> body;
  body << -1.065, -0.76, 0.0, 1.065, 0.76, 0.85;
  Lidar lidar(lc, 1, body);
  const PointCloud c = lidar.sweep(scene, 0, [](double) { return Isometry3::Identity(); });
  EXPECT_GT(lidar.stats().self_masked, 0);
  const Isometry3 T = lidar.extrinsic();
  for (PointCloud::Index i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = T * c.point(i).cast<double>();
    EXPECT_FALSE(std::abs(p.x()) < 1.0 && std::abs(p.y()) < 0.7) << "a return under the body";
  }
}

}  // namespace
}  // namespace wiln::sim

// Deskewing (issue 3: "a synthetic rotating-lidar sweep taken while the sensor moves (translation + yaw rate
// as on a skid-steer turning at 1 rad/s) comes back within 1 mm of the same scene scanned while static").
// The prior used here is the real pipeline: synthetic IMU (100 Hz) + wheels (10 Hz) through run_prior.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <random>

#include "prior_sim.hpp"
#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/prior/deskew.hpp"
#include "wiln/prior/offline.hpp"

using namespace wiln;
using namespace wiln::prior;

namespace {
constexpr double kDeg = M_PI / 180.0;

// A closed room (walls x = ±15, y = ±10, floor −1.5, ceiling 6) with two round pillars, in the world frame.
struct Scene {
  struct Pillar {
    double x, y, r;
  };
  std::vector<Pillar> pillars = {{4.0, 3.0, 0.6}, {-3.0, -4.0, 1.0}};

  // Nearest hit along o + s·d (s > 0).
  Eigen::Vector3d cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    double best = std::numeric_limits<double>::infinity();
    const double planes[6][2] = {{0, 15}, {0, -15}, {1, 10}, {1, -10}, {2, -1.5}, {2, 6}};
    for (const auto& p : planes) {
      const int ax = static_cast<int>(p[0]);
      if (std::abs(d(ax)) < 1e-12) continue;
      const double s = (p[1] - o(ax)) / d(ax);
      if (s > 1e-9) best = std::min(best, s);
    }
    for (const auto& c : pillars) {
      const double ox = o.x() - c.x, oy = o.y() - c.y;
      const double a = d.x() * d.x() + d.y() * d.y(), b = 2 * (ox * d.x() + oy * d.y()), cc = ox * ox + oy * oy - c.r * c.r;
      const double disc = b * b - 4 * a * cc;
      if (a < 1e-12 || disc < 0) continue;
      const double s = (-b - std::sqrt(disc)) / (2 * a);
      if (s > 1e-9) best = std::min(best, s);
    }
    return o + best * d;
  }

  // Distance from a world point to the nearest surface.
  double distance(const Eigen::Vector3d& p) const {
    double d = std::min({std::abs(p.x() - 15), std::abs(p.x() + 15), std::abs(p.y() - 10), std::abs(p.y() + 10),
                         std::abs(p.z() + 1.5), std::abs(p.z() - 6)});
    for (const auto& c : pillars) d = std::min(d, std::abs(std::hypot(p.x() - c.x, p.y() - c.y) - c.r));
    return d;
  }
};

enum class Stamping { OusterNs, VelodyneSecondsToEnd, AbsoluteSeconds };

struct Sweep {
  PointCloud cloud;                    // skewed, lidar frame at each point's time
  std::vector<Eigen::Vector3d> world;  // the true world hit of each point
  std::vector<double> t_abs;
};

// A 16-beam, 1024-column spinning lidar over [t0, t0 + 0.1 s) on the robot of `m`.
Sweep take_sweep(const sim::Motion& m, const Isometry3& T_robot_lidar, double t0, Stamping st, const Scene& scene,
                 bool moving = true) {
  const int cols = 1024, rows = 16;
  Sweep s;
  s.cloud.resize(cols * rows);
  std::vector<float> tv(static_cast<std::size_t>(cols * rows));
  int i = 0;
  for (int c = 0; c < cols; ++c) {
    const double t = t0 + 0.1 * c / cols;
    const Isometry3 T_wl = m.pose(moving ? t : t0) * T_robot_lidar;
    const double az = 2 * M_PI * c / cols;
    for (int r = 0; r < rows; ++r, ++i) {
      const double el = (-15.0 + 2.0 * r) * kDeg;
      const Eigen::Vector3d d_l(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Eigen::Vector3d hit = scene.cast(T_wl.translation(), T_wl.linear() * d_l);
      s.world.push_back(hit);
      s.t_abs.push_back(t);
      s.cloud.point(i) = (T_wl.inverse() * hit).cast<float>();
      switch (st) {
        case Stamping::OusterNs: tv[static_cast<std::size_t>(i)] = static_cast<float>(std::llround((t - t0) * 1e9)); break;
        case Stamping::VelodyneSecondsToEnd: tv[static_cast<std::size_t>(i)] = static_cast<float>(t - (t0 + 0.1)); break;
        case Stamping::AbsoluteSeconds: tv[static_cast<std::size_t>(i)] = static_cast<float>(t); break;
      }
    }
  }
  const char* name = st == Stamping::OusterNs ? "t" : st == Stamping::VelodyneSecondsToEnd ? "time" : "timestamp";
  s.cloud.stamp = st == Stamping::VelodyneSecondsToEnd ? t0 + 0.1 : t0;
  auto& D = s.cloud.add_descriptor(name, 1);
  for (std::size_t k = 0; k < tv.size(); ++k) D(0, static_cast<Eigen::Index>(k)) = tv[k];
  return s;
}

// The skid-steer of the issue: 1 m/s forward while turning at 1 rad/s.
sim::Motion turning_robot(double t0) {
  sim::Motion m;
  m.t0 = t0;
  m.v = {1.0, 0, 0};
  m.w = {0, 0, 1.0};
  return m;
}

TrajectoryBuffer prior_of(const sim::Motion& m, double t_begin, double t_end) {
  WheelData w;
  for (double t = t_begin; t <= t_end + 1e-9; t += 0.1) w.wheels.push_back(m.wheels(t, 1.0));
  std::vector<ImuSample> imu;
  for (int k = 0; t_begin + k * 0.01 <= t_end + 1e-9; ++k) imu.push_back(m.imu(t_begin + k * 0.01));
  return run_prior(imu, w, {}).trajectory();
}

struct Scores {
  double max_error = 0;       // m, |deskewed − the static scan's point|
  double max_surface = 0;     // m, distance of the deskewed point (placed from the reference pose) to the scene
  double max_raw_error = 0;   // m, the same without deskewing
};

Scores score(const Sweep& s, const PointCloud& out, const Isometry3& T_world_lidar_ref, const Scene& scene) {
  Scores sc;
  const Isometry3 T_ref_world = T_world_lidar_ref.inverse();
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    const Eigen::Vector3d expected = T_ref_world * s.world[static_cast<std::size_t>(i)];
    sc.max_error = std::max(sc.max_error, (out.point(i).cast<double>() - expected).norm());
    sc.max_raw_error = std::max(sc.max_raw_error, (s.cloud.point(i).cast<double>() - expected).norm());
    sc.max_surface = std::max(sc.max_surface, scene.distance(T_world_lidar_ref * out.point(i).cast<double>()));
  }
  return sc;
}
}  // namespace

TEST(Deskew, MovingSweepComesBackWithinOneMillimetreOfTheStaticScene) {
  const Scene scene;
  const Isometry3 T_rl = from_xyz_rpy(0.3, 0.0, 0.6, 0, 0, 0.2);
  struct Case {
    Stamping st;
    DeskewReference ref;
    double t0;
    const char* what;
  };
  const std::vector<Case> cases = {{Stamping::OusterNs, DeskewReference::Start, 1.0, "ouster ns, ref start"},
                                   {Stamping::OusterNs, DeskewReference::End, 1.0, "ouster ns, ref end"},
                                   {Stamping::VelodyneSecondsToEnd, DeskewReference::Stamp, 1.0, "velodyne s to end, ref stamp"},
                                   {Stamping::VelodyneSecondsToEnd, DeskewReference::Start, 1.0, "velodyne s to end, ref start"},
                                   {Stamping::AbsoluteSeconds, DeskewReference::Start, 100.0, "absolute s, ref start"}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    const sim::Motion m = turning_robot(c.t0 - 1.0);
    const TrajectoryBuffer traj = prior_of(m, c.t0 - 1.0, c.t0 + 1.0);
    Sweep s = take_sweep(m, T_rl, c.t0, c.st, scene);
    DeskewOptions o;
    o.reference = c.ref;
    Deskewer dk(o, T_rl);
    PointCloud out = s.cloud;
    const DeskewReport rep = dk.apply(out, traj);
    ASSERT_TRUE(rep.deskewed);
    const double t_ref_expected = c.ref == DeskewReference::Start ? c.t0
                                  : c.ref == DeskewReference::End ? c.t0 + 0.1 * 1023 / 1024
                                                                  : s.cloud.stamp;
    EXPECT_NEAR(rep.reference_time, t_ref_expected, 1e-5);
    EXPECT_DOUBLE_EQ(out.stamp, rep.reference_time);
    const Scores sc = score(s, out, m.pose(rep.reference_time) * T_rl, scene);
    std::cout << "[ measured ] deskew " << c.what << " (" << to_string(rep.unit) << "): max error " << sc.max_error * 1e3
              << " mm, max distance to the static scene " << sc.max_surface * 1e3 << " mm; without deskew "
              << sc.max_raw_error << " m; largest correction " << rep.max_shift << " m\n";
    EXPECT_LT(sc.max_error, 1e-3);
    EXPECT_LT(sc.max_surface, 1e-3);
    EXPECT_GT(sc.max_raw_error, 0.5);  // the distortion was real: the test can fail
  }
}

TEST(Deskew, StaticSweepIsUnchanged) {
  const Scene scene;
  sim::Motion still;
  const TrajectoryBuffer traj = prior_of(still, 0.0, 2.0);
  Sweep s = take_sweep(still, Isometry3::Identity(), 1.0, Stamping::OusterNs, scene, false);
  PointCloud out = s.cloud;
  Deskewer dk;
  const DeskewReport rep = dk.apply(out, traj);
  EXPECT_TRUE(rep.deskewed);
  EXPECT_LT(rep.max_shift, 1e-6);
  EXPECT_LT((out.points() - s.cloud.points()).cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(Deskew, DetectsTheUnitOfPerPointTime) {
  PointCloud c(4);
  c.points().setZero();
  c.stamp = 1690309709.285;
  auto& t = c.add_descriptor("t", 1);
  t << 0, 3000, 5.0e7, 9.97456e7;  // Ouster: integer ns (values of the norlab scans)
  auto pt = detect_point_times(c);
  ASSERT_TRUE(pt);
  EXPECT_EQ(pt->unit, TimeUnit::Nanoseconds);
  EXPECT_NEAR(pt->max, 0.0997456, 1e-9);
  c.remove_descriptor("t");
  auto& s = c.add_descriptor("time", 1);
  s << -0.1f, -0.05f, -0.01f, 0.0f;  // Velodyne: float seconds, stamp at the end
  pt = detect_point_times(c);
  ASSERT_TRUE(pt);
  EXPECT_EQ(pt->unit, TimeUnit::Seconds);
  EXPECT_NEAR(pt->min, -0.1, 1e-7);
  // Absolute stamps near a large stamp cannot be held by a float: a clear error, not garbage.
  s << 1690309709.2f, 1690309709.25f, 1690309709.3f, 1690309709.35f;
  try {
    detect_point_times(c);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("32-bit floats"), std::string::npos) << e.what();
  }
  // Values fitting no unit.
  s << 0.5f, 7.25f, 3.5f, 4.0f;
  EXPECT_THROW(detect_point_times(c), Error);
  s << 0, NAN, 0, 0;
  EXPECT_THROW(detect_point_times(c), Error);
}

TEST(Deskew, ScanWithoutPerPointTimePassesThroughWithOneWarning) {
  std::vector<std::string> printed;
  Warnings w([&](const std::string& m) { printed.push_back(m); });
  TrajectoryBuffer traj;
  traj.push(0.0, Isometry3::Identity());
  Deskewer dk({}, Isometry3::Identity(), &w);
  for (int k = 0; k < 3; ++k) {
    PointCloud c(2);
    c.points() << 1, 2, 3, 4, 5, 6;
    const PointCloud before = c;
    const DeskewReport rep = dk.apply(c, traj);
    EXPECT_FALSE(rep.deskewed);
    EXPECT_EQ(c.points(), before.points());
  }
  EXPECT_EQ(printed.size(), 1u);
  EXPECT_EQ(w.count("deskew_no_time"), 3);
}

TEST(Deskew, PriorNotCoveringTheSweepIsAClearError) {
  TrajectoryBuffer traj;
  for (int k = 0; k <= 100; ++k) traj.push(2.0 + k * 0.01, Isometry3::Identity());
  PointCloud c(2);
  c.points().setOnes();
  c.stamp = 1.0;
  c.add_descriptor("time", 1) << 0.0f, 0.05f;
  Deskewer dk;
  try {
    dk.apply(c, traj);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("before the prior's start"), std::string::npos) << e.what();
  }
}

TEST(Deskew, NormalsRotateWithTheirPoints) {
  // Pure yaw of 0.1 rad over the sweep: a normal taken at the end turns by −0.1 rad into the start frame.
  TrajectoryBuffer traj;
  for (int k = 0; k <= 20; ++k) traj.push(k * 0.01, from_xyz_rpy(0, 0, 0, 0, 0, 1.0 * k * 0.01));
  PointCloud c(2);
  c.points() << 10, 10, 0, 0, 0, 0;
  c.add_descriptor("time", 1) << 0.0f, 0.1f;
  c.add_descriptor(descriptor::kNormals, 3, 0.0f, true) << 1, 1, 0, 0, 0, 0;
  Deskewer dk;
  dk.apply(c, traj);
  const Eigen::Vector3f n = c.descriptor(descriptor::kNormals).col(1);
  EXPECT_NEAR(std::atan2(n.y(), n.x()), 0.1, 1e-6);
  EXPECT_NEAR(n.norm(), 1.0f, 1e-6f);
  EXPECT_NEAR(c.point(1).y(), 10 * std::sin(0.1), 1e-5);
}

TEST(Deskew, GridMatchesExactPerPointInterpolationForRandomTimes) {
  WILN_SEEDED_RNG();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  sim::Motion m;
  m.v = Eigen::Vector3d(2.0 * u(rng), 0.3 * (u(rng) - 0.5), 0);
  m.w = Eigen::Vector3d(0.2 * (u(rng) - 0.5), 0.2 * (u(rng) - 0.5), 2.0 * (u(rng) - 0.5));
  TrajectoryBuffer traj;
  for (int k = 0; k <= 40; ++k) traj.push(k * 0.01, m.pose(k * 0.01));
  const double sweep = 0.05 + 0.1 * u(rng), stamp = 0.05;
  PointCloud c(5000);
  std::vector<double> off(5000);
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    c.point(i) = Eigen::Vector3f(float(200 * (u(rng) - 0.5)), float(200 * (u(rng) - 0.5)), float(20 * (u(rng) - 0.5)));
    off[static_cast<std::size_t>(i)] = sweep * u(rng);
  }
  const PointCloud in = c;
  const double t_ref = stamp + sweep * u(rng);
  const Isometry3 T_ref_w = traj.at(t_ref).inverse();
  deskew_points(c, off, stamp, [&](double t) { return T_ref_w * traj.at(t); });
  double worst = 0;
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d exact = T_ref_w * traj.at(stamp + off[static_cast<std::size_t>(i)]) * in.point(i).cast<double>();
    worst = std::max(worst, (c.point(i).cast<double>() - exact).norm());
  }
  // Grid chord bound r·(ω h)²/8 ≈ 1e-6 m at 140 m, plus float storage of 100 m coordinates (≈ 8e-6 m).
  EXPECT_LT(worst, 3e-5);
}

// Deskewing with the real per-point time of a Norlab robot's lidar (issue 3: "with the real per-point `t`
// field of ../shared/data/norlab_icp_mapper/scans read and applied"). Four consecutive 10 Hz scans,
// ≈ 41.4 k points each, read through io::read_cloud.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "prior_sim.hpp"
#include "test_support.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/prior/deskew.hpp"
#include "wiln/prior/offline.hpp"

using namespace wiln;
using namespace wiln::prior;

namespace {
// cloud_<sec>_<nsec>.vtk → the scan stamp.
double stamp_of(const std::filesystem::path& p) {
  const std::string s = p.stem().string();  // cloud_1690309709_285305600
  const auto a = s.find('_'), b = s.rfind('_');
  return std::stod(s.substr(a + 1, b - a - 1)) + std::stod(s.substr(b + 1)) * 1e-9;
}

std::vector<std::filesystem::path> scans(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  for (const auto& f : std::filesystem::directory_iterator(dir))
    if (f.path().extension() == ".vtk") out.push_back(f.path());
  std::sort(out.begin(), out.end());
  return out;
}

double wrap(double a) { return std::remainder(a, 2 * M_PI); }
}  // namespace

TEST(DeskewRealData, PerPointTimeIsTheSweepTimeOfASpinningLidar) {
  WILN_REQUIRE_DATA("norlab_icp_mapper/scans");
  const auto files = scans(data_path_);
  ASSERT_EQ(files.size(), 4u);
  for (const auto& f : files) {
    PointCloud c = io::read_cloud(f);
    c.stamp = stamp_of(f);
    const auto pt = detect_point_times(c);
    ASSERT_TRUE(pt) << f << ": no per-point time field read";
    const double sweep = pt->max - pt->min;
    // The azimuth of each point must advance linearly with its time, one turn per sweep (10 Hz): that is
    // what makes the field usable for deskewing. Fit the phase for both spin directions.
    double best_frac = 0, best_dir = 0;
    for (double dir : {-1.0, 1.0}) {
      const double b = dir * 2 * M_PI / 0.1;
      double sx = 0, sy = 0;
      for (Eigen::Index i = 0; i < c.size(); ++i) {
        const double ph = std::atan2(c.point(i).y(), c.point(i).x()) - b * pt->offsets[static_cast<std::size_t>(i)];
        sx += std::cos(ph);
        sy += std::sin(ph);
      }
      const double a = std::atan2(sy, sx);
      std::size_t ok = 0, n = 0;
      for (Eigen::Index i = 0; i < c.size(); ++i) {
        if (c.point(i).head<2>().norm() < 2.0) continue;  // the robot's own body and near returns
        ++n;
        const double res = wrap(std::atan2(c.point(i).y(), c.point(i).x()) - a - b * pt->offsets[static_cast<std::size_t>(i)]);
        ok += std::abs(res) < 15.0 * M_PI / 180.0;
      }
      const double frac = double(ok) / double(n);
      if (frac > best_frac) best_frac = frac, best_dir = dir;
    }
    std::cout << "[ measured ] " << f.filename().string() << ": " << c.size() << " points, time field '" << pt->field
              << "' (" << to_string(pt->unit) << "), sweep " << sweep * 1e3 << " ms, "
              << 100 * best_frac << " % of points on the azimuth-time line (" << (best_dir < 0 ? "clockwise" : "counter-clockwise")
              << " spin)\n";
    EXPECT_GT(sweep, 0.095);
    EXPECT_LT(sweep, 0.1005);
    EXPECT_GT(best_frac, 0.95);
  }
}

TEST(DeskewRealData, RealTimesAppliedPointByPointWithATurningPrior) {
  WILN_REQUIRE_DATA("norlab_icp_mapper/scans");
  const auto f = scans(data_path_).front();
  PointCloud raw = io::read_cloud(f);
  raw.stamp = stamp_of(f);
  const auto pt = detect_point_times(raw);
  ASSERT_TRUE(pt);
  // A skid-steer turning at 1 rad/s and 1 m/s through this sweep, the lidar 0.5 m above the robot origin;
  // the prior from synthetic IMU + wheels through the real pipeline, starting 1 s before the scan.
  sim::Motion m;
  m.t0 = raw.stamp - 1.0;
  m.v = {1.0, 0, 0};
  m.w = {0, 0, 1.0};
  const Isometry3 T_rl = from_xyz_rpy(0, 0, 0.5, 0, 0, 0);
  WheelData w;
  std::vector<ImuSample> imu;
  for (int k = 0; k <= 200; ++k) imu.push_back(m.imu(m.t0 + k * 0.01));
  for (int k = 0; k <= 20; ++k) w.wheels.push_back(m.wheels(m.t0 + k * 0.1, 1.0));
  const TrajectoryBuffer traj = run_prior(imu, w, {}).trajectory();
  PointCloud out = raw;
  Deskewer dk({}, T_rl);
  const DeskewReport rep = dk.apply(out, traj);
  ASSERT_TRUE(rep.deskewed);
  // Independent expectation per point, from the closed-form motion at that point's own time.
  const Isometry3 T_ref_w = (m.pose(rep.reference_time) * T_rl).inverse();
  double worst = 0, worst_range = 0;
  for (Eigen::Index i = 0; i < raw.size(); ++i) {
    const double t = raw.stamp + pt->offsets[static_cast<std::size_t>(i)];
    const Eigen::Vector3d expected = T_ref_w * (m.pose(t) * T_rl) * raw.point(i).cast<double>();
    const double r = raw.point(i).cast<double>().norm();
    const double e = (out.point(i).cast<double>() - expected).norm();
    if (e > worst) worst = e, worst_range = r;
  }
  std::cout << "[ measured ] real scan, 1 rad/s + 1 m/s prior: largest correction " << rep.max_shift
            << " m, max deviation from the per-point closed form " << worst * 1e3 << " mm (at range " << worst_range
            << " m)\n";
  // (This check found a grid-spacing bug in the last interval of the sweep: 1.05 mm at 49 m before the fix.)
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(rep.max_shift, 5.0);  // ≈ 0.1 rad × up to 195 m: the real times really moved the points
}

TEST(DeskewRealData, RealRobotMotionFromItsTrajectoryIsSmall) {
  WILN_REQUIRE_DATA("norlab_icp_mapper/scans");
  // trajectory.csv: the robot's pose at each scan stamp (ICP odometry, ≈ 9 cm over 14 scans).
  std::ifstream in(data_path_.parent_path() / "trajectory.csv");
  std::string line;
  std::getline(in, line);
  TrajectoryOptions o;
  o.max_gap = 0.15;  // poses at 10 Hz here, not 100 Hz
  TrajectoryBuffer traj(o);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> c;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    const double t = std::stod(c[0]) + std::stod(c[1]) * 1e-9;
    const Eigen::Quaterniond q(std::stod(c[10]), std::stod(c[7]), std::stod(c[8]), std::stod(c[9]));
    traj.push(t, Isometry3(Eigen::Translation3d(std::stod(c[4]), std::stod(c[5]), std::stod(c[6])) * q.normalized()));
  }
  ASSERT_GE(traj.size(), 4u);
  Deskewer dk;
  int n = 0;
  for (const auto& f : scans(data_path_)) {
    PointCloud c = io::read_cloud(f);
    c.stamp = stamp_of(f);
    if (!traj.covers(c.stamp + 0.1)) continue;
    const DeskewReport rep = dk.apply(c, traj);
    std::cout << "[ measured ] " << f.filename().string() << " with the recorded trajectory: largest correction "
              << rep.max_shift * 1e3 << " mm\n";
    EXPECT_TRUE(rep.deskewed);
    EXPECT_LT(rep.max_shift, 0.5);  // an almost static robot: a small correction, but not none
    EXPECT_GT(rep.max_shift, 1e-4);
    ++n;
  }
  EXPECT_GE(n, 3);
}

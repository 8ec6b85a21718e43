// Registration on real lidar scans recorded by others (../shared/data; see its README for the references).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "test_support.hpp"
#include "wiln/core/config.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/registration/icp.hpp"
#include "wiln/registration/standalone.hpp"

using namespace wiln;
using namespace wiln::registration;

namespace {

StandaloneConfig shipped() {
  const auto doc = config::Document::load((test::source_dir() / "config" / "wiln.yaml").string());
  return read_standalone_config(doc.section("registration"), doc.section("register"));
}

StandaloneConfig from_yaml(const std::string& yaml) {
  const auto doc = config::Document::from_string(yaml, "test");
  return read_standalone_config(doc.section("registration"), doc.section("register"));
}

// libpointmatcher's regression criterion, as its utest/ui/icp/GeneralTests.cpp computes it: over every
// coefficient of the homogeneous 4×N reading (the row of ones included), the median of
// |cur·p − ref·p| divided by the median of |cur·p|; it passes under 0.05.
double libpointmatcher_relative_error(const PointCloud& reading, const Isometry3& cur, const Isometry3& ref) {
  std::vector<double> diff, data;
  for (Eigen::Index i = 0; i < reading.size(); ++i) {
    const Eigen::Vector3d p = reading.point(i).cast<double>();
    const Eigen::Vector3d a = cur * p, b = ref * p;
    for (int d = 0; d < 3; ++d) {
      diff.push_back(std::abs(a(d) - b(d)));
      data.push_back(std::abs(a(d)));
    }
    diff.push_back(0.0);
    data.push_back(1.0);
  }
  // libpointmatcher sorts and takes element size/2.
  std::sort(diff.begin(), diff.end());
  std::sort(data.begin(), data.end());
  return diff[diff.size() / 2] / data[data.size() / 2];
}

StandaloneResult run(const StandaloneConfig& cfg, const PointCloud& reading, const PointCloud& reference,
                     const Isometry3& initial) {
  StandaloneRegistration reg(cfg);
  reg.set_reference(reference);
  return reg.register_reading(reading, initial);
}

}  // namespace

TEST(IcpReal, SmallGicpPairFromIdentityWithTheShippedConfiguration) {
  WILN_REQUIRE_DATA("small_gicp/source.ply");
  const auto dir = test::data_dir() / "small_gicp";
  const PointCloud source = io::read_cloud(dir / "source.ply");
  const PointCloud target = io::read_cloud(dir / "target.ply");
  const Isometry3 truth = read_matrix_file((dir / "T_target_source.txt").string());
  const StandaloneResult r = run(shipped(), source, target, Isometry3::Identity());
  ASSERT_TRUE(r.final_stage.converged) << r.final_stage.message;
  const PoseError e = pose_error(r.final_stage.transform, truth);
  std::cout << "small_gicp: " << e.translation * 100 << " cm, " << e.rotation * 180 / M_PI << " deg, "
            << r.total_iterations << " iterations\n";
  // The pair's two published references differ by 1.9 cm / 0.23°: 3 cm / 0.3° is as tight as it allows.
  EXPECT_LT(e.translation, 0.03);
  EXPECT_LT(e.rotation, 0.3 * M_PI / 180);
  EXPECT_GT(r.final_stage.overlap, 0.6);
}

TEST(IcpReal, TrimmedRatioStallIsAFixedPointNotACheckerArtifact) {
  // The finding of docs/registration.md: with η_d = 0.7 and no coarse stage, from identity (0.5 m off), the
  // chain settles ~48 cm from the reference, and stays there even when the differential checker is
  // disabled (thresholds ~0, 100 iterations). Ratios ≥ 0.8 converge; and η_d = 0.7 converges from a guess
  // within ~0.25 m, the situation of teach and repeat where the prior is close.
  WILN_REQUIRE_DATA("small_gicp/source.ply");
  const auto dir = test::data_dir() / "small_gicp";
  const PointCloud source = io::read_cloud(dir / "source.ply");
  const PointCloud target = io::read_cloud(dir / "target.ply");
  const Isometry3 truth = read_matrix_file((dir / "T_target_source.txt").string());

  const auto chain_only = from_yaml("register: {coarse_stages: []}\n");
  const auto stalled = run(chain_only, source, target, Isometry3::Identity());
  EXPECT_GT(pose_error(stalled.final_stage.transform, truth).translation, 0.30);

  const auto no_checker = from_yaml(
      "registration: {transformation_checkers: {differential: {min_diff_rotation: 1.0e-12, "
      "min_diff_translation: 1.0e-12}, counter: {max_iterations: 100}}}\nregister: {coarse_stages: []}\n");
  const auto long_run = run(no_checker, source, target, Isometry3::Identity());
  EXPECT_EQ(long_run.final_stage.iterations, 100);
  EXPECT_GT(pose_error(long_run.final_stage.transform, truth).translation, 0.30);

  const auto ratio08 = from_yaml("registration: {outlier_filter: {trimmed_distance: {ratio: 0.8}}}\nregister: {coarse_stages: []}\n");
  EXPECT_LT(pose_error(run(ratio08, source, target, Isometry3::Identity()).final_stage.transform, truth).translation, 0.03);

  // Halfway to the reference (0.25 m off): the chain alone converges.
  Isometry3 halfway = truth;
  halfway.translation() *= 0.5;
  const auto close = run(chain_only, source, target, halfway);
  EXPECT_TRUE(close.final_stage.converged);
  EXPECT_LT(pose_error(close.final_stage.transform, truth).translation, 0.03);
}

TEST(IcpReal, LibpointmatcherCloudsWithinTheirOwnCriterion) {
  WILN_REQUIRE_DATA("libpointmatcher/cloud.00000.vtk");
  const auto dir = test::data_dir() / "libpointmatcher";
  const PointCloud ref = io::read_cloud(dir / "cloud.00000.vtk");
  const PointCloud reading = io::read_cloud(dir / "cloud.00001.vtk");
  const Isometry3 ref6 = read_matrix_file((dir / "icp_data/defaultIdentityDataPointsFilter.ref_trans").string());
  const Isometry3 ref4 = read_matrix_file((dir / "icp_data/force4DOFForPointToPlaneMinimizer.ref_trans").string());

  // Their 6-DOF chain (defaultIdentityDataPointsFilter.yaml) in wiln's terms.
  const auto six = from_yaml(
      "registration:\n  reading_filters: []\n  reference: {surface_normals: {knn: 10}}\n"
      "  matcher: {knn: 1, epsilon: 0}\n  outlier_filter: {trimmed_distance: {ratio: 0.75}}\n"
      "  error_minimizer: {force_4dof: false}\n"
      "  transformation_checkers: {differential: {smooth_length: 4}, counter: {max_iterations: 40}}\n"
      "register: {coarse_stages: []}\n");
  const auto r6 = run(six, reading, ref, Isometry3::Identity());
  const double c6 = libpointmatcher_relative_error(reading, r6.final_stage.transform, ref6);
  // Their 4-DOF chain (force4DOFForPointToPlaneMinimizer.yaml).
  const auto four = from_yaml(
      "registration:\n  reading_filters: []\n  reference: {surface_normals: {knn: 15}}\n"
      "  matcher: {knn: 10, max_distance: 1.5, epsilon: 1}\n"
      "  outlier_filter: {trimmed_distance: {ratio: 0.8}, surface_normal: {max_angle: 0.42, knn: 12}}\n"
      "  error_minimizer: {force_4dof: true}\n"
      "  transformation_checkers: {differential: {smooth_length: 2}, counter: {max_iterations: 100},\n"
      "                            bound: {max_rotation: 0.5, max_translation: 2}}\n"
      "register: {coarse_stages: []}\n");
  const auto r4 = run(four, reading, ref, Isometry3::Identity());
  const double c4 = libpointmatcher_relative_error(reading, r4.final_stage.transform, ref4);
  // wiln's shipped chain against the 6-DOF reference (its 4-DOF chain keeps the coarse stage's roll/pitch).
  const auto rs = run(shipped(), reading, ref, Isometry3::Identity());
  const double cs = libpointmatcher_relative_error(reading, rs.final_stage.transform, ref6);
  std::cout << "libpointmatcher criterion (relative median error): 6-DOF chain " << c6
            << ", 4-DOF chain " << c4 << ", shipped chain vs 6-DOF reference " << cs << "\n";
  EXPECT_LT(c6, 0.05);
  EXPECT_LT(c4, 0.05);
  EXPECT_LT(cs, 0.05);
}

namespace {
Isometry3 car_truth() {
  // carCloudList.csv: the pose of each cloud (row-major 4×4); cloud 400 is the identity, so 401 → 400 is
  // the pose of 401: 14.5° about an axis far from vertical, a hard initial error.
  std::ifstream f(test::data_dir() / "libpointmatcher" / "carCloudList.csv");
  std::string line;
  std::getline(f, line);
  std::getline(f, line);
  std::getline(f, line);
  return parse_matrix(line.substr(line.find(',') + 1), "carCloudList.csv");
}
// A guess 5° closer to the truth than identity: 5° of the truth's rotation (same axis) and the same share
// of its translation, leaving an initial error of 9.5°.
Isometry3 closer_by_5deg(const Isometry3& truth) {
  const Eigen::AngleAxisd aa(truth.linear());
  const double f = (5.0 * M_PI / 180) / aa.angle();
  Isometry3 g = Isometry3::Identity();
  g.linear() = Eigen::AngleAxisd(aa.angle() * f, aa.axis()).toRotationMatrix();
  g.translation() = truth.translation() * f;
  return g;
}
}  // namespace

TEST(IcpReal, CarClouds14DegreesFromIdentityAndFromACloserGuess) {
  WILN_REQUIRE_DATA("libpointmatcher/car_cloud400.csv");
  { WILN_REQUIRE_DATA("libpointmatcher/carCloudList.csv"); }  // the truth (a scope: the macro declares a name)
  const auto dir = test::data_dir() / "libpointmatcher";
  const PointCloud ref = io::read_cloud(dir / "car_cloud400.csv");
  const PointCloud reading = io::read_cloud(dir / "car_cloud401.csv");
  const Isometry3 truth = car_truth();
  EXPECT_NEAR(rotation_angle(truth.linear()) * 180 / M_PI, 14.54, 0.01);

  // Measured (docs/registration.md): the shipped configuration (6-DOF coarse stage, then the chain)
  // converges to ≈1 cm / 0.19° from identity and from 5° closer. The 4-DOF chain alone cannot: 60 % of
  // this rotation is roll/pitch, which 4-DOF leaves to the prior (84 cm / 11° from identity).
  for (const Isometry3& init : {Isometry3(Isometry3::Identity()), closer_by_5deg(truth)}) {
    const auto r = run(shipped(), reading, ref, init);
    ASSERT_TRUE(r.final_stage.usable()) << r.final_stage.message;
    const PoseError e = pose_error(r.final_stage.transform, truth);
    std::cout << "car 401->400 from " << rotation_angle((truth.inverse() * init).linear()) * 180 / M_PI
              << " deg: " << e.translation * 100 << " cm, " << e.rotation * 180 / M_PI << " deg\n";
    EXPECT_LT(e.translation, 0.02);
    EXPECT_LT(e.rotation, 0.3 * M_PI / 180);
  }
  // The chain alone, 6-DOF (the default), converges too; forced to 4-DOF it cannot.
  const auto chain_only = run(from_yaml("register: {coarse_stages: []}\n"), reading, ref, Isometry3::Identity());
  EXPECT_LT(pose_error(chain_only.final_stage.transform, truth).rotation, 0.3 * M_PI / 180);
  const auto four = run(from_yaml("registration:\n  error_minimizer: {force_4dof: true}\nregister: {coarse_stages: []}\n"),
                        reading, ref, Isometry3::Identity());
  EXPECT_GT(pose_error(four.final_stage.transform, truth).rotation, 5.0 * M_PI / 180);
}

TEST(IcpReal, NorlabConsecutiveScansRegisterToNearIdentity) {
  // Four consecutive 10 Hz scans of an almost static robot (≈ 9 cm over 14 scans): each registers to the
  // previous one within a few centimetres of the recorded odometry increment.
  WILN_REQUIRE_DATA("norlab_icp_mapper/scans");
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(test::data_dir() / "norlab_icp_mapper" / "scans"))
    files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 4u);
  Icp icp(shipped().chain);
  for (size_t i = 1; i < files.size(); ++i) {
    icp.set_reference(io::read_cloud(files[i - 1]));
    const IcpResult r = icp.register_reading(io::read_cloud(files[i]), Isometry3::Identity());
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_LT(r.transform.translation().norm(), 0.05) << files[i];
    EXPECT_LT(rotation_angle(r.transform.linear()), 0.5 * M_PI / 180);
    EXPECT_GT(r.overlap, 0.5);
  }
}

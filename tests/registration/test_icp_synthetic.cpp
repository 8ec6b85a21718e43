// The ICP chain on synthetic structured scenes with fresh random inputs (seed printed on failure).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "scenes.hpp"
#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/registration/icp.hpp"

using namespace wiln;
using namespace wiln::registration;

namespace {
// The chain without the lidar-frame reading filters (scenes are not centred on a robot).
IcpConfig plain_chain(bool four_dof) {
  IcpConfig c;
  c.reading_filters.clear();
  c.error_minimizer.force_4dof = four_dof;
  c.trimmed_ratio = 0.9;
  c.transformation_checkers.min_diff_rotation = 1e-6;
  c.transformation_checkers.min_diff_translation = 1e-5;
  c.transformation_checkers.max_iterations = 100;
  return c;
}
}  // namespace

TEST(IcpSynthetic, RecoversKnownRigidTransforms6Dof) {
  WILN_SEEDED_RNG();
  const PointCloud reference = test::courtyard(rng, 40000, 0.005f);
  Icp icp(plain_chain(false));
  icp.set_reference(reference);
  std::uniform_real_distribution<double> t(-0.3, 0.3), a(-0.05, 0.05);
  for (int trial = 0; trial < 5; ++trial) {
    const Isometry3 truth = from_xyz_rpy(t(rng), t(rng), t(rng) / 3, a(rng), a(rng), 2 * a(rng));
    // An independent sampling of the same scene, expressed in the reading frame.
    const PointCloud reading = test::courtyard(rng, 20000, 0.005f).transformed(truth.inverse());
    const IcpResult r = icp.register_reading(reading, Isometry3::Identity());
    ASSERT_TRUE(r.converged) << to_string(r.stop_reason) << " " << r.message;
    const PoseError e = pose_error(r.transform, truth);
    EXPECT_LT(e.translation, 0.01) << "trial " << trial;
    EXPECT_LT(e.rotation, 0.1 * M_PI / 180) << "trial " << trial;
    EXPECT_GT(r.overlap, 0.8);
    ASSERT_EQ(r.eigenvalues.size(), 6);
    EXPECT_GT(r.eigenvalues(0), 0);  // every direction constrained in a courtyard
  }
}

TEST(IcpSynthetic, FourDofRecoversYawAndTranslationAndNeverChangesRollPitch) {
  WILN_SEEDED_RNG();
  const PointCloud reference = test::courtyard(rng, 40000, 0.005f);
  Icp icp(plain_chain(true));
  icp.set_reference(reference);
  std::uniform_real_distribution<double> t(-0.3, 0.3), a(-0.08, 0.08);
  for (int trial = 0; trial < 4; ++trial) {
    const double roll = a(rng) / 4, pitch = a(rng) / 4;
    const Isometry3 truth = from_xyz_rpy(t(rng), t(rng), t(rng) / 3, roll, pitch, a(rng));
    const PointCloud reading = test::courtyard(rng, 20000, 0.005f).transformed(truth.inverse());
    // The prior carries the true roll/pitch (as the IMU would) and a wrong yaw and position.
    const Eigen::Vector3d rpy_truth = rpy_of(truth.linear());
    const Isometry3 prior = from_xyz_rpy(0, 0, 0, rpy_truth(0), rpy_truth(1), 0);
    const IcpResult r = icp.register_reading(reading, prior);
    ASSERT_TRUE(r.usable()) << r.message;
    // Roll and pitch are those of the prior: the gravity direction of the estimate is untouched.
    const Eigen::Vector3d up_prior = prior.linear().transpose() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_result = r.transform.linear().transpose() * Eigen::Vector3d::UnitZ();
    EXPECT_LT((up_prior - up_result).norm(), 1e-9);
    const PoseError e = pose_error(r.transform, truth);
    EXPECT_LT(e.translation, 0.01);
    EXPECT_LT(e.rotation, 0.1 * M_PI / 180);
    ASSERT_EQ(r.eigenvalues.size(), 4);
  }
}

TEST(IcpSynthetic, SelfRegistrationGivesIdentity) {
  WILN_SEEDED_RNG();
  // libpointmatcher's test, with knn = 1: every point pairs with itself. (With knn = 7 the extra neighbours
  // on curved trunks and at edges pull by ~1 mm: a real property of multi-neighbour point-to-plane, not an
  // identity.) Both exact and approximate (ε = 1) search must find the point itself.
  const PointCloud noisy = test::courtyard(rng, 30000, 0.01f);
  const PointCloud exact = test::courtyard(rng, 30000, 0.0f);
  for (int knn : {1, 2})
    for (bool four : {false, true}) {
      IcpConfig c = plain_chain(four);
      c.matcher.knn = 1;
      c.matcher.epsilon = knn == 1 ? 1.0 : 0.0;
      const PointCloud& cloud = knn == 1 ? noisy : exact;
      Icp icp(c);
      icp.set_reference(cloud);
      const IcpResult r = icp.register_reading(cloud, Isometry3::Identity());
      ASSERT_TRUE(r.converged);
      EXPECT_LT((r.transform.matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-4)
          << "case " << knn << " 4dof " << four;
      EXPECT_LT(r.residual, 1e-6);
      EXPECT_DOUBLE_EQ(r.overlap, 1.0);
    }
}

TEST(IcpSynthetic, PlaneShiftedAlongItsNormalReturnsExactlyThatShift) {
  WILN_SEEDED_RNG();
  // libpointmatcher's test: a plane moved 1 m along its normal; the plane constrains only that direction
  // (and two rotations), so the minimum-norm solve must not slide along it.
  const PointCloud reference = test::plane(rng, 5000, 10);
  const PointCloud reading = test::plane(rng, 5000, 10).transformed(from_xyz_rpy(0, 0, 1.0, 0, 0, 0));
  for (bool four : {false, true}) {
    IcpConfig c = plain_chain(four);
    c.trimmed_ratio = 1.0;
    c.matcher.max_distance = 5.0;
    Icp icp(c);
    icp.set_reference(reference);
    const IcpResult r = icp.register_reading(reading, Isometry3::Identity());
    ASSERT_TRUE(r.usable()) << r.message;
    EXPECT_NEAR(r.transform.translation().z(), -1.0, 1e-4);
    EXPECT_NEAR(r.transform.translation().x(), 0.0, 1e-4);
    EXPECT_NEAR(r.transform.translation().y(), 0.0, 1e-4);
    EXPECT_LT(rotation_angle(r.transform.linear()), 1e-5);
    // Localizability: the plane leaves x, y and yaw unconstrained: three (near-)zero eigenvalues in 6-DOF,
    // three in 4-DOF (yaw, x, y).
    const double largest = r.eigenvalues.maxCoeff();
    EXPECT_LT(r.eigenvalues(0), 1e-6 * largest);
    EXPECT_LT(r.eigenvalues(2), 1e-6 * largest);
  }
}

TEST(IcpSynthetic, FailuresAreReportedNotThrownNorReturnedAsTransforms) {
  WILN_SEEDED_RNG();
  const PointCloud reference = test::courtyard(rng, 20000);
  Icp icp(plain_chain(false));
  icp.set_reference(reference);

  // Far away: no match within d_max.
  const IcpResult far = icp.register_reading(reference, from_xyz_rpy(500, 0, 0, 0, 0, 0));
  EXPECT_EQ(far.stop_reason, StopReason::NoMatches);
  EXPECT_FALSE(far.usable());

  // Empty reading.
  const IcpResult empty = icp.register_reading(PointCloud(), Isometry3::Identity());
  EXPECT_EQ(empty.stop_reason, StopReason::EmptyReading);

  // A NaN prior.
  Isometry3 nan_prior = Isometry3::Identity();
  nan_prior(0, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(icp.register_reading(reference, nan_prior).stop_reason, StopReason::NotFinite);

  // NaN points in the reading are dropped, the rest registers.
  PointCloud with_nan = reference;
  with_nan.point(0).setConstant(std::numeric_limits<float>::quiet_NaN());
  EXPECT_TRUE(icp.register_reading(with_nan, Isometry3::Identity()).converged);

  // Bound checker: a prior 1.5 m off with a 0.5 m bound must fail, and the failed estimate is not returned.
  IcpConfig tight = plain_chain(false);
  tight.transformation_checkers.max_translation = 0.5;
  Icp bounded(tight);
  bounded.set_reference(reference);
  const Isometry3 prior = from_xyz_rpy(1.5, 0.8, 0, 0, 0, 0);
  const IcpResult b = bounded.register_reading(reference, prior);
  EXPECT_EQ(b.stop_reason, StopReason::BoundExceeded) << to_string(b.stop_reason);
  EXPECT_FALSE(b.usable());
  EXPECT_TRUE(b.transform.isApprox(prior));

  // An empty or non-finite reference is an input error.
  EXPECT_THROW(icp.set_reference(PointCloud()), Error);
}

TEST(IcpSynthetic, PointToPointRecoversTransformsToo) {
  WILN_SEEDED_RNG();
  const PointCloud reference = test::courtyard(rng, 40000, 0.0f);
  IcpConfig c = plain_chain(false);
  c.error_minimizer.type = ErrorMinimizerType::PointToPoint;
  c.matcher.knn = 1;
  Icp icp(c);
  icp.set_reference(reference);
  const Isometry3 truth = from_xyz_rpy(0.15, -0.1, 0.05, 0.01, -0.01, 0.03);
  const IcpResult r = icp.register_reading(reference.transformed(truth.inverse()), Isometry3::Identity());
  ASSERT_TRUE(r.usable()) << r.message;
  const PoseError e = pose_error(r.transform, truth);
  EXPECT_LT(e.translation, 0.005);
  EXPECT_LT(e.rotation, 0.05 * M_PI / 180);
}

TEST(IcpConfig, ReadsTable1DefaultsAndRejectsUnknownKeys) {
  const IcpConfig d = read_icp_config(config::Section(YAML::Node(), "registration"));
  EXPECT_EQ(d.matcher.knn, 7);
  EXPECT_DOUBLE_EQ(d.matcher.epsilon, 1.0);
  EXPECT_DOUBLE_EQ(d.matcher.max_distance, 2.0);
  EXPECT_DOUBLE_EQ(d.trimmed_ratio, 0.7);
  EXPECT_DOUBLE_EQ(d.transformation_checkers.min_diff_rotation, 0.001);
  EXPECT_DOUBLE_EQ(d.transformation_checkers.min_diff_translation, 0.01);
  EXPECT_EQ(d.transformation_checkers.max_iterations, 40);
  EXPECT_FALSE(d.error_minimizer.force_4dof);  // 6-DOF by default (error_minimizer.hpp says why)
  EXPECT_EQ(d.reference.normals.knn, 15);
  ASSERT_EQ(d.reading_filters.size(), 4u);

  auto bad = config::load_string("matcher: {knn: 7, max_dist: 2}\n");
  try {
    read_icp_config(config::Section(bad, "registration"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("registration.matcher.max_dist"), std::string::npos) << e.what();
  }
  auto range = config::load_string("outlier_filter: {trimmed_distance: {ratio: 0}}\n");
  EXPECT_THROW(read_icp_config(config::Section(range, "registration")), ConfigError);
  auto type = config::load_string("error_minimizer: {type: point_to_line}\n");
  EXPECT_THROW(read_icp_config(config::Section(type, "registration")), ConfigError);
}

// The scan overlap is the report's (§5.3: share of reading points within 0.5 m of the map): a reading whose
// ground is raised 0.7 m (snow on the ground since the teach) overlaps far less than a clean one, while the share
// of points with a kept pair — the measure before — stays above η_d whatever the alignment.
TEST(IcpSynthetic, OverlapDropsWhenTheGroundIsRaisedBySnow) {
  WILN_SEEDED_RNG();
  const PointCloud reference = test::courtyard(rng, 40000, 0.005f);
  IcpConfig c;
  c.reading_filters.clear();
  Icp icp(c);
  icp.set_reference(reference);
  const PointCloud clean = test::courtyard(rng, 20000, 0.005f);
  PointCloud snowy = clean;
  int raised = 0;
  for (Eigen::Index i = 0; i < snowy.size(); ++i)
    if (snowy.points()(2, i) < -1.45f) {
      snowy.points()(2, i) += 0.7f;
      ++raised;
    }
  ASSERT_GT(raised, 5000);
  const IcpResult a = icp.register_reading(clean, Isometry3::Identity());
  const IcpResult b = icp.register_reading(snowy, Isometry3::Identity());
  std::printf("[ measured ] overlap clean %.3f, ground raised 0.7 m %.3f (paired share %.3f / %.3f)\n", a.overlap,
              b.overlap, a.paired_share, b.paired_share);
  EXPECT_GT(a.overlap, 0.95);
  EXPECT_LT(b.overlap, a.overlap - 0.15);
  EXPECT_GT(b.paired_share, 0.7);  // the old measure did not see it
  // At a pose 1.5 m off (a registration stuck in a wrong minimum, one iteration), the overlap says so too.
  IcpConfig one = c;
  one.transformation_checkers.max_iterations = 1;
  Icp stuck(one);
  stuck.set_reference(reference);
  const IcpResult w = stuck.register_reading(clean, from_xyz_rpy(1.5, -1.0, 0, 0, 0, 0.1));
  std::printf("[ measured ] overlap 1.5 m off: %.3f (paired share %.3f)\n", w.overlap, w.paired_share);
  EXPECT_LT(w.overlap, 0.8);
}

// The localizability eigenvalues are about the sensor: the same reading against the same surfaces gives the same
// eigenvalues whether or not the reference also holds a far cluster that moves its centroid 150 m away (a map
// cropped differently). Before, the rotation eigenvalues scaled with the distance to the reference's mean.
TEST(IcpSynthetic, LocalizabilityDoesNotDependOnTheReferencesCentroid) {
  WILN_SEEDED_RNG();
  const PointCloud yard = test::courtyard(rng, 40000, 0.005f);
  PointCloud with_far = yard;
  const Eigen::Index n0 = with_far.size();
  PointCloud far_cluster = test::courtyard(rng, 40000, 0.005f).transformed(from_xyz_rpy(300, 0, 0, 0, 0, 0));
  with_far.resize(n0 + far_cluster.size());
  with_far.points().rightCols(far_cluster.size()) = far_cluster.points();
  IcpConfig c;
  c.reading_filters.clear();
  const PointCloud reading = test::courtyard(rng, 20000, 0.005f);
  Eigen::VectorXd ev[2];
  for (int k = 0; k < 2; ++k) {
    Icp icp(c);
    icp.set_reference(k == 0 ? yard : with_far);
    const IcpResult r = icp.register_reading(reading, Isometry3::Identity());
    ASSERT_TRUE(r.usable()) << r.message;
    ASSERT_EQ(r.eigenvalues.size(), 6);
    ev[k] = r.eigenvalues;
  }
  std::printf("[ measured ] smallest eigenvalue %.6g / %.6g, largest %.6g / %.6g\n", ev[0](0), ev[1](0), ev[0](5),
              ev[1](5));
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(ev[1](i), ev[0](i), 1e-3 * ev[0](5)) << i;
}

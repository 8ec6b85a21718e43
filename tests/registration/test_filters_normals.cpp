// Reading filters (Table 1: η_s, b_1, b_2, r; plus voxel grid) and surface normals (n_n).
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <tuple>

#include "scenes.hpp"
#include "test_support.hpp"
#include "wiln/core/config.hpp"
#include "wiln/core/error.hpp"
#include "wiln/registration/kdtree.hpp"
#include "wiln/registration/reading_filters.hpp"
#include "wiln/registration/surface_normals.hpp"

using namespace wiln;
using namespace wiln::registration;

TEST(ReadingFilters, RandomSamplingKeepsTheRatioAndIsDeterministic) {
  WILN_SEEDED_RNG();
  const PointCloud c = test::courtyard(rng, 50000);
  RandomSamplingFilter f(0.7, 3);
  PointCloud a = c, b = c;
  f.apply(a);
  f.apply(b);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_TRUE(a.points() == b.points());
  // Binomial: σ = sqrt(n p (1-p)) ≈ 102 points; 5σ.
  EXPECT_NEAR(static_cast<double>(a.size()) / c.size(), 0.7, 5 * 102.0 / c.size());
}

TEST(ReadingFilters, BoundingBoxRemovesInsideAndRadiusKeepsTheShell) {
  PointCloud c(4);
  c.points() << 0, -1, 5, 100, 0, 0, 0, 0, 0, 0, 0, 0;
  PointCloud b = c;
  BoundingBoxFilter({-1.5, 0.5, -1, 1, -1, 0.5}).apply(b);
  ASSERT_EQ(b.size(), 2);
  EXPECT_EQ(b.point(0).x(), 5.0f);
  PointCloud r = c;
  RadiusFilter(80.0, 0.5).apply(r);
  ASSERT_EQ(r.size(), 2);  // 0 is below min_radius, 100 beyond r
  EXPECT_EQ(r.point(0).x(), -1.0f);
  PointCloud keep_inside = c;
  BoundingBoxFilter({-1.5, 0.5, -1, 1, -1, 0.5}, false).apply(keep_inside);
  EXPECT_EQ(keep_inside.size(), 2);
}

TEST(ReadingFilters, VoxelGridKeepsOneRealPointPerVoxel) {
  WILN_SEEDED_RNG();
  const PointCloud c = test::courtyard(rng, 20000);
  PointCloud v = c;
  VoxelGridFilter(1.0).apply(v);
  EXPECT_LT(v.size(), c.size() / 3);
  std::set<std::tuple<int, int, int>> seen;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const auto k = v.point(i).array().floor().cast<int>();
    EXPECT_TRUE(seen.insert({k.x(), k.y(), k.z()}).second) << "two points in one voxel";
  }
}

TEST(ReadingFilters, ChainFromConfigAndErrors) {
  auto doc = config::load_string(
      "reading_filters:\n"
      "  - bounding_box: {x_min: -1.5, x_max: 0.5, y_min: -1, y_max: 1, z_min: -1, z_max: 0.5}\n"
      "  - random_sampling: {ratio: 0.5}\n"
      "  - radius: {max_radius: 40}\n"
      "  - voxel_grid: {size: 0.2}\n");
  config::Section s(doc, "registration");
  const auto chain = make_reading_filters(s, "reading_filters", {});
  ASSERT_EQ(chain.size(), 4u);
  EXPECT_EQ(chain[1]->name(), "random_sampling");

  auto bad_name = config::load_string("reading_filters:\n  - random_samplin: {ratio: 0.5}\n");
  config::Section s2(bad_name, "registration");
  try {
    make_reading_filters(s2, "reading_filters", {});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("random_samplin"), std::string::npos) << e.what();
  }
  auto bad_key = config::load_string("reading_filters:\n  - radius: {max_radus: 5}\n");
  config::Section s3(bad_key, "registration");
  EXPECT_THROW(make_reading_filters(s3, "reading_filters", {}), ConfigError);
  auto bad_range = config::load_string("reading_filters:\n  - random_sampling: {ratio: 1.5}\n");
  config::Section s4(bad_range, "registration");
  EXPECT_THROW(make_reading_filters(s4, "reading_filters", {}), ConfigError);
  auto bad_box = config::load_string("reading_filters:\n  - bounding_box: {x_min: 1, x_max: 0}\n");
  config::Section s5(bad_box, "registration");
  EXPECT_THROW(make_reading_filters(s5, "reading_filters", {}), ConfigError);
}

TEST(SurfaceNormals, PlaneCylinderAndCornerAreRightAndOriented) {
  WILN_SEEDED_RNG();
  // A tilted plane seen from above: normals equal the plane normal, pointing to the sensor side.
  PointCloud pl = test::plane(rng, 3000, 5);
  const Eigen::Matrix3f tilt = Eigen::AngleAxisf(0.3f, Eigen::Vector3f(1, 2, 0).normalized()).toRotationMatrix();
  pl.points() = tilt * pl.points();
  KdTree t1(pl.points());
  EXPECT_EQ(compute_surface_normals(pl, t1, {}, Eigen::Vector3f(0, 0, 10)), 0);
  const Eigen::Vector3f n_true = tilt * Eigen::Vector3f::UnitZ();
  const auto& N = pl.descriptor(descriptor::kNormals);
  for (Eigen::Index i = 0; i < pl.size(); ++i) ASSERT_GT(N.col(i).dot(n_true), 0.9999f) << i;

  // A cylinder r = 1 m seen from outside its axis: radial normals, pointing outward toward the sensor.
  PointCloud cy(4000);
  std::uniform_real_distribution<float> a(0, 2 * static_cast<float>(M_PI)), h(0, 3);
  for (Eigen::Index i = 0; i < cy.size(); ++i) {
    const float t = a(rng);
    cy.points().col(i) = Eigen::Vector3f(std::cos(t), std::sin(t), h(rng));
  }
  KdTree t2(cy.points());
  PointCloud seen = cy;
  compute_surface_normals(seen, t2, {}, Eigen::Vector3f(0, 0, 1.5f));  // sensor inside: normals inward
  const auto& Nc = seen.descriptor(descriptor::kNormals);
  double worst = 1;
  for (Eigen::Index i = 0; i < cy.size(); ++i) {
    const Eigen::Vector3f radial(cy.point(i).x(), cy.point(i).y(), 0);
    worst = std::min(worst, static_cast<double>(-Nc.col(i).dot(radial.normalized())));
  }
  EXPECT_GT(worst, 0.98);  // 15 neighbours on a 1 m radius: curvature bias well under 11°

  // A corner of three faces: away from the edges each face's normal is its axis.
  PointCloud co(3000);
  std::uniform_real_distribution<float> u(0.0f, 2.0f);
  for (Eigen::Index i = 0; i < co.size(); ++i) {
    const int f = static_cast<int>(i % 3);
    Eigen::Vector3f p(u(rng), u(rng), u(rng));
    p(f) = 0;
    co.points().col(i) = p;
  }
  KdTree t3(co.points());
  compute_surface_normals(co, t3, {}, Eigen::Vector3f(1, 1, 1));
  const auto& No = co.descriptor(descriptor::kNormals);
  int checked = 0;
  for (Eigen::Index i = 0; i < co.size(); ++i) {
    const int f = static_cast<int>(i % 3);
    const Eigen::Vector3f p = co.point(i);
    bool interior = true;
    for (int d = 0; d < 3; ++d)
      if (d != f && p(d) < 0.4f) interior = false;
    if (!interior) continue;
    ++checked;
    EXPECT_GT(No(f, i), 0.999f) << "face " << f;
  }
  EXPECT_GT(checked, 500);
}

TEST(SurfaceNormals, DegenerateNeighbourhoodsAreFlaggedNeverNaN) {
  // A line, duplicated points and a two-point cloud: no plane anywhere.
  PointCloud line(50);
  for (Eigen::Index i = 0; i < 50; ++i) line.points().col(i) = Eigen::Vector3f(0.1f * i, 0, 0);
  KdTree t(line.points());
  EXPECT_EQ(compute_surface_normals(line, t, {}, Eigen::Vector3f(0, 0, 5)), 50);
  const auto& N = line.descriptor(descriptor::kNormals);
  EXPECT_TRUE(N.allFinite());
  EXPECT_EQ(line.descriptor(descriptor::kNormalValid).sum(), 0.0f);

  PointCloud dup(20);
  dup.points().setConstant(1.0f);
  KdTree t2(dup.points());
  EXPECT_EQ(compute_surface_normals(dup, t2, {}, Eigen::Vector3f::Zero()), 20);
  EXPECT_TRUE(dup.descriptor(descriptor::kNormals).allFinite());

  PointCloud two(2);
  two.points() << 0, 1, 0, 0, 0, 0;
  KdTree t3(two.points());
  EXPECT_EQ(compute_surface_normals(two, t3, {}, Eigen::Vector3f(0, 0, 1)), 2);
  EXPECT_TRUE(two.descriptor(descriptor::kNormals).allFinite());
}

// Surface normals of the map (report §3.3 post filter 1; ALGORITHMS.md §2): planes, cylinders, corners; no NaN;
// degenerate flagged; and the incremental update equals a recomputation from scratch.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

#include "synthetic_scans.hpp"
#include "test_support.hpp"
#include "wiln/mapping/mapper.hpp"
#include "wiln/registration/kdtree.hpp"
#include "wiln/registration/surface_normals.hpp"

using namespace wiln;
using namespace wiln::mapping;

namespace {

MappingConfig normals_config() {
  MappingConfig c;
  c.dynamic_filter.enabled = false;
  c.reference.background = false;
  c.input_filters.clear();
  return c;
}

PointCloud cloud_of(const std::vector<Eigen::Vector3f>& pts) {
  PointCloud c(static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) c.points().col(static_cast<Eigen::Index>(i)) = pts[i];
  return c;
}

double angle_deg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::clamp(static_cast<double>(a.normalized().dot(b.normalized())), -1.0, 1.0)) * 180.0 / M_PI;
}

void expect_finite_unit(const PointCloud& m) {
  const auto& N = m.descriptor(descriptor::kNormals);
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    ASSERT_TRUE(N.col(i).allFinite()) << i;
    ASSERT_NEAR(N.col(i).norm(), 1.0, 1e-4) << i;
  }
}

}  // namespace

TEST(MapNormals, TiltedPlane) {
  WILN_SEEDED_RNG();
  std::uniform_real_distribution<float> jitter(-0.005f, 0.005f);
  const Eigen::Vector3f n_true = Eigen::Vector3f(-0.2f, -0.1f, 1.0f).normalized();
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const float x = 2.0f + 0.12f * static_cast<float>(i) + jitter(rng), y = -2.0f + 0.12f * static_cast<float>(j) + jitter(rng);
      pts.emplace_back(x, y, 0.2f * x + 0.1f * y + 3.0f);
    }
  Mapper mapper(normals_config(), std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  const auto st = mapper.update(cloud_of(pts), Isometry3::Identity());
  ASSERT_EQ(st.inserted, static_cast<std::int64_t>(pts.size()));
  EXPECT_EQ(st.normals, st.inserted);
  const PointCloud m = mapper.local_map_cloud();
  expect_finite_unit(m);
  const auto& N = m.descriptor(descriptor::kNormals);
  const auto& V = m.descriptor(descriptor::kNormalValid);
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    ASSERT_EQ(V(0, i), 1.0f);
    const Eigen::Vector3f n = N.col(i);
    EXPECT_LT(std::min(angle_deg(n, n_true), angle_deg(n, -n_true)), 1.0) << i;
    EXPECT_GT(n.dot(-m.point(i)), 0) << "normal not oriented toward the sensor at the origin";
  }
}

TEST(MapNormals, CylinderNormalsAreRadial) {
  const float radius = 0.6f;
  std::vector<Eigen::Vector3f> pts;
  // The half facing the sensor at the origin: the cylinder's axis at (5, 0), vertical.
  for (int a = 0; a <= 24; ++a) {
    const float th = static_cast<float>(M_PI) * (0.5f + static_cast<float>(a) / 24.0f);
    for (int k = 0; k < 30; ++k)
      pts.emplace_back(5.0f + radius * std::cos(th), radius * std::sin(th), -1.0f + 0.11f * static_cast<float>(k));
  }
  Mapper mapper(normals_config(), std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  mapper.update(cloud_of(pts), Isometry3::Identity());
  const PointCloud m = mapper.local_map_cloud();
  expect_finite_unit(m);
  const auto& N = m.descriptor(descriptor::kNormals);
  int checked = 0;
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    const Eigen::Vector3f p = m.point(i);
    if (p.z() < -0.5f || p.z() > 1.6f) continue;  // away from the open ends
    const Eigen::Vector3f radial = Eigen::Vector3f(p.x() - 5.0f, p.y(), 0).normalized();
    const float edge = std::abs(std::atan2(p.y(), p.x() - 5.0f));
    if (edge < 0.6f * static_cast<float>(M_PI) || edge > 0.95f * static_cast<float>(M_PI)) continue;
    EXPECT_LT(angle_deg(N.col(i), radial), 4.0) << p.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 100);  // ρ thins the 7.9 cm angular sampling
}

TEST(MapNormals, CornerFacesAndEdgesNeverNaN) {
  // Three faces of a box corner at (5, 5, 1): x = 5, y = 5 and z = 1, seen from the sensor at the origin
  // (outside the corner's octant): normals −x, −y, −z.
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 25; ++i)
    for (int j = 0; j < 25; ++j) {
      const float a = 0.12f * static_cast<float>(i) + 0.06f, b = 0.12f * static_cast<float>(j) + 0.06f;
      pts.emplace_back(5.0f, 5.0f + a, 1.0f + b);
      pts.emplace_back(5.0f + a, 5.0f, 1.0f + b);
      pts.emplace_back(5.0f + a, 5.0f + b, 1.0f);
    }
  Mapper mapper(normals_config(), std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  mapper.update(cloud_of(pts), Isometry3::Identity());
  const PointCloud m = mapper.local_map_cloud();
  expect_finite_unit(m);
  const auto& N = m.descriptor(descriptor::kNormals);
  int faces = 0;
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    const Eigen::Vector3f p = m.point(i);
    const Eigen::Vector3f q = p - Eigen::Vector3f(5, 5, 1);
    Eigen::Vector3f expect;
    float edge;
    if (q.x() == 0) {
      expect = -Eigen::Vector3f::UnitX();
      edge = std::min(q.y(), q.z());
    } else if (q.y() == 0) {
      expect = -Eigen::Vector3f::UnitY();
      edge = std::min(q.x(), q.z());
    } else {
      expect = -Eigen::Vector3f::UnitZ();
      edge = std::min(q.x(), q.y());
    }
    if (edge < 0.5f) continue;
    EXPECT_LT(angle_deg(N.col(i), expect), 1.0) << p.transpose();
    ++faces;
  }
  EXPECT_GT(faces, 1000);
}

TEST(MapNormals, LinesAreDegenerateNotNaN) {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 40; ++i) pts.emplace_back(4.0f + 0.12f * static_cast<float>(i), 2.0f, 1.0f);  // a wire
  pts.emplace_back(-6.0f, -6.0f, 2.0f);                                                         // alone
  Mapper mapper(normals_config(), std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  const auto st = mapper.update(cloud_of(pts), Isometry3::Identity());
  EXPECT_EQ(st.degenerate, static_cast<std::int64_t>(pts.size()));
  const PointCloud m = mapper.local_map_cloud();
  expect_finite_unit(m);
  const auto& V = m.descriptor(descriptor::kNormalValid);
  const auto& N = m.descriptor(descriptor::kNormals);
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    EXPECT_EQ(V(0, i), 0.0f);
    EXPECT_GT(N.col(i).dot(-m.point(i).normalized()), 0.999f);  // the direction toward the sensor
  }
  // The reference marks them degenerate too (zero normal → normal_valid 0 in registration::Reference).
  const auto ref = mapper.reference(0);
  ASSERT_TRUE(ref);
  EXPECT_EQ(ref->degenerate_normals(), ref->size());
}

// The incremental update (new points, and old points whose neighbourhood gained or lost a point) gives exactly
// what a recomputation of every normal over the final map gives.
namespace {

// Drives 12 scans through the yard (a box leaves at the 7th) into a mapper with the given recompute delay; returns
// the normals computed per update and checks, after every update, that no new point waits and that every
// pending old point was dirtied less than `delay` updates ago.
struct YardDrive {
  std::vector<std::int64_t> normals;
  std::int64_t removed = 0, dirty = 0, waiting_max = 0, waiting_last = 0;
};
YardDrive drive_yard(Mapper& mapper, std::mt19937_64 rng, int delay) {
  YardDrive d;
  test::Scene scene = test::yard_scene();
  test::ScanOptions so;
  so.azimuth_step_deg = 0.6;
  for (int k = 0; k < 12; ++k) {
    if (k == 6) scene.boxes.erase(scene.boxes.begin() + 4);  // a box leaves: its points get removed
    const Isometry3 T = test::pose_xyz_yaw(-8.0 + 1.3 * k, 0.5 * std::sin(0.7 * k), 1.2, 0.1 * k);
    const auto st = mapper.update(test::scan_scene(scene, T, rng, so), T);
    d.normals.push_back(st.normals);
    d.removed += st.removed;
    d.dirty += st.dirty;
    d.waiting_max = std::max(d.waiting_max, st.normals_waiting);
    const auto now = static_cast<std::uint8_t>(k + 1);
    std::int64_t waiting = 0;
    mapper.local_map_for_testing().for_each_cell([&](Cell& cell) {
      for (const std::uint32_t bi : cell.occupied)
        for (const MapPoint& m : cell.blocks[bi]->points) {
          EXPECT_FALSE(m.flags & MapPoint::kNew) << "a new point without its normal after update " << k;
          if (m.flags & MapPoint::kDirty) {
            ++waiting;
            EXPECT_LT(static_cast<std::uint8_t>(now - m.dirty_since), delay) << "update " << k;
            EXPECT_LE(cell.blocks[bi]->normals_due, static_cast<std::uint64_t>(k + 1 + delay));
          }
        }
    });
    EXPECT_EQ(waiting, st.normals_waiting) << "update " << k;
    d.waiting_last = st.normals_waiting;
  }
  return d;
}

// Every normal of the local map against a recomputation from scratch (kd-tree over the whole map).
void expect_equals_recomputation(const Mapper& mapper, const MappingConfig& cfg) {
  const PointCloud m = mapper.local_map_cloud();
  const auto& N = m.descriptor(descriptor::kNormals);
  const auto& V = m.descriptor(descriptor::kNormalValid);
  const auto& O = m.descriptor(descriptor::kObservationDirection);
  const auto& K = m.descriptor("normal_knn_radius");
  registration::KdTree tree(m.points());
  const int k = cfg.surface_normals.knn;
  const float maxd = static_cast<float>(cfg.surface_normals.max_distance);
  std::vector<std::uint32_t> idx(static_cast<std::size_t>(k));
  std::vector<float> d2(static_cast<std::size_t>(k));
  std::int64_t mismatches = 0;
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    const int found = tree.knn(m.point(i).data(), k, maxd, 0.0f, idx.data(), d2.data());
    Eigen::Matrix3Xf nb(3, found);
    for (int j = 0; j < found; ++j) nb.col(j) = m.point(idx[static_cast<std::size_t>(j)]) - m.point(i);
    const auto n = registration::plane_normal(nb, cfg.surface_normals.min_planarity_ratio);
    const float radius = found == k ? std::sqrt(d2[static_cast<std::size_t>(k - 1)]) : maxd;
    const bool ok = n.has_value();
    bool same = ok == (V(0, i) > 0.5f) && std::abs(radius - K(0, i)) < 1e-5f;
    if (same && ok) {
      const Eigen::Vector3f o = n->dot(O.col(i)) < 0 ? Eigen::Vector3f(-*n) : *n;
      same = (o - N.col(i)).norm() < 1e-3f;
    }
    mismatches += !same;
  }
  // Ties at the k-th distance (another, equally near neighbour set) may give another normal: measured 0–1 per run
  // over 120 runs. (Before the dirty marking's radius slack, a removed k-th neighbour at exactly r_k could leave a
  // point stale: 36 of 62 395 with seed 6087575653211605808, hidden by a 0.05 % allowance.)
  EXPECT_LE(mismatches, 3) << mismatches << " of " << m.size();
}

// The yard drives' mapper: the dynamic filter on (removals change neighbourhoods too) and a recompute delay.
MappingConfig delayed_config(int delay) {
  MappingConfig c = normals_config();
  c.dynamic_filter.enabled = true;
  c.surface_normals.recompute_delay = delay;
  return c;
}

}  // namespace

TEST(MapNormals, IncrementalEqualsRecomputation) {
  WILN_SEEDED_RNG();
  const MappingConfig cfg = delayed_config(0);
  Mapper mapper(cfg, std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  const YardDrive d = drive_yard(mapper, rng, 1);
  EXPECT_GT(d.dirty, 1000);
  EXPECT_GT(d.removed, 0);
  EXPECT_EQ(d.waiting_max, 0);
  expect_equals_recomputation(mapper, cfg);
}

// With a recompute delay, old points wait at most that many updates (checked after every update), a point
// dirtied again meanwhile is computed once (fewer normals than with no delay on the same scans), a cell stored
// while normals wait says so (its loader recomputes them), and flush() leaves every normal equal to a
// recomputation from scratch.
TEST(MapNormals, DelayedRecomputationIsBoundedAndComplete) {
  WILN_SEEDED_RNG();
  Mapper now_mapper(delayed_config(0), std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  const YardDrive now = drive_yard(now_mapper, rng, 1);  // (a delay of 0 checks as "waits less than 1")
  const MappingConfig cfg = delayed_config(3);
  auto late_storage = std::make_shared<InMemoryCellStorage>();
  Mapper late_mapper(cfg, late_storage, MapMode::Teach);
  const YardDrive late = drive_yard(late_mapper, rng, 3);  // the same scans (the same generator state)
  const auto total = [](const YardDrive& d) { return std::accumulate(d.normals.begin(), d.normals.end(), std::int64_t{0}); };
  EXPECT_GT(late.waiting_max, 100);
  // Computed during the drive plus still waiting (flush computes those): fewer than without the delay, so points
  // dirtied more than once meanwhile were computed once. (The maps differ a little: the filter saw other normals.)
  EXPECT_LT(total(late) + late.waiting_last, total(now)) << "a delay must save recomputations";

  // A stored cell keeps the fact that normals wait.
  LocalMap& map = late_mapper.local_map_for_testing();
  std::int64_t stored_waiting = 0, loaded_waiting = 0;
  map.for_each_cell([&](Cell& cell) {
    std::int64_t w = 0;
    for (const std::uint32_t bi : cell.occupied)
      for (const MapPoint& m : cell.blocks[bi]->points) w += (m.flags & MapPoint::kDirty) != 0;
    if (w == 0) return;
    stored_waiting += w;
    const auto loaded = LocalMap::cell_from_cloud(map.geometry(), cell.key, LocalMap::to_cloud(cell), 0.6f, 1.0f);
    for (const std::uint32_t bi : loaded->occupied) {
      std::int64_t lw = 0;
      for (const MapPoint& m : loaded->blocks[bi]->points) lw += (m.flags & MapPoint::kDirty) != 0;
      EXPECT_EQ(loaded->blocks[bi]->normals_pending(), lw > 0);
      loaded_waiting += lw;
    }
  });
  EXPECT_GT(stored_waiting, 0);
  EXPECT_EQ(loaded_waiting, stored_waiting);

  // A checkpoint while normals wait, then flush(): it must complete them and write those cells again, so that
  // the store keeps no pending marker.
  late_mapper.checkpoint();
  late_mapper.sync();
  late_mapper.flush();
  std::int64_t markers = 0;
  for (const auto& [key, cloud] : late_storage->contents()) {
    const auto& K = cloud.descriptor("normal_knn_radius");
    for (Eigen::Index i = 0; i < cloud.size(); ++i) markers += !(K(0, i) >= 0);
  }
  EXPECT_EQ(markers, 0) << "stored cells still say normals wait";
  std::int64_t left = 0;
  map.for_each_cell([&](Cell& cell) {
    for (const std::uint32_t bi : cell.occupied) {
      EXPECT_FALSE(cell.blocks[bi]->normals_pending());
      for (const MapPoint& m : cell.blocks[bi]->points) left += (m.flags & (MapPoint::kNew | MapPoint::kDirty)) != 0;
    }
  });
  EXPECT_EQ(left, 0);
  expect_equals_recomputation(late_mapper, cfg);
}

// Cells that leave RAM while normals wait (a small window that moves along the drive) are completed first, with
// their neighbours still loaded: the finished store holds no pending marker.
TEST(MapNormals, DelayedNormalsAreCompleteWhenCellsLeave) {
  WILN_SEEDED_RNG();
  MappingConfig cfg = delayed_config(3);
  cfg.cell_size = 4.0;
  cfg.sensor_range = 6.0;
  cfg.buffer_cells = 0;
  cfg.rewindow_cells = 1;
  auto storage = std::make_shared<InMemoryCellStorage>();
  Mapper mapper(cfg, storage, MapMode::Teach);
  const YardDrive d = drive_yard(mapper, rng, 3);
  EXPECT_GT(d.waiting_max, 100);
  EXPECT_GT(mapper.voxel_stats().cells_unloaded, 0);
  mapper.flush();
  std::int64_t markers = 0, stored = 0;
  for (const auto& [key, cloud] : storage->contents()) {
    const auto& K = cloud.descriptor("normal_knn_radius");
    for (Eigen::Index i = 0; i < cloud.size(); ++i) markers += !(K(0, i) >= 0);
    stored += cloud.size();
  }
  EXPECT_GT(stored, 2000);
  EXPECT_EQ(markers, 0) << "cells left RAM with normals still pending";
}

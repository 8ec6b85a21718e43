// The local map's index: ρ queries and k-nearest neighbours against brute force, the ρ insertion rule, cell
// round trips.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/mapping/local_map.hpp"
#include "wiln/mapping/mapper.hpp"

using namespace wiln;
using namespace wiln::mapping;

namespace {

Eigen::Vector3f random_unit(std::mt19937_64& rng) {
  std::normal_distribution<float> n(0, 1);
  Eigen::Vector3f v(n(rng), n(rng), n(rng));
  return v.normalized();
}

// Points clustered (surface-like and sparse) across cell and block borders.
std::vector<Eigen::Vector3f> random_points(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<float> u(-25, 25), small(-0.5f, 0.5f);
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < n; ++i) {
    if (i % 3 == 0)
      p.emplace_back(u(rng), u(rng), u(rng) * 0.2f);
    else {
      const Eigen::Vector3f c = p.empty() ? Eigen::Vector3f::Zero() : p[static_cast<std::size_t>(i / 3 * 3)];
      p.push_back(c + Eigen::Vector3f(small(rng), small(rng), small(rng)) * 3.0f);
    }
  }
  return p;
}

MappingConfig quiet_config() {
  MappingConfig c;
  c.dynamic_filter.enabled = false;
  c.reference.background = false;
  c.input_filters.clear();
  return c;
}

}  // namespace

TEST(LocalMap, GeometryKeepsVoxelAtLeastTwoRho) {
  for (const double rho : {0.02, 0.1, 0.15, 0.3, 0.7, 1.5}) {
    const GridGeometry g = GridGeometry::make(20.0, rho);
    EXPECT_DOUBLE_EQ(g.block_size * g.blocks_per_cell, 20.0);
    EXPECT_NEAR(g.voxel_size * g.voxels_per_block, g.block_size, 1e-12);
    if (2 * rho <= g.block_size) {
      EXPECT_GE(g.voxel_size + 1e-12, 2 * rho) << rho;
    }
  }
  const GridGeometry g = GridGeometry::make(20.0, 0.1);
  EXPECT_EQ(g.blocks_per_cell, 10);
  EXPECT_EQ(g.voxels_per_block, 10);
}

TEST(LocalMap, QueriesMatchBruteForce) {
  WILN_SEEDED_RNG();
  LocalMap map(GridGeometry::make(20.0, 0.1));
  const auto pts = random_points(rng, 6000);
  for (const auto& p : pts) {
    MapPoint mp;
    mp.position = p;
    map.append(mp);
  }
  // Half the queries before commit (tails), half after.
  std::uniform_real_distribution<float> u(-26, 26);
  for (int round = 0; round < 2; ++round) {
    for (int q = 0; q < 300; ++q) {
      const Eigen::Vector3f x = q % 2 ? Eigen::Vector3f(u(rng), u(rng), u(rng) * 0.2f)
                                      : Eigen::Vector3f(pts[static_cast<std::size_t>(q) % pts.size()] + random_unit(rng) * 0.3f);
      for (const float r : {0.05f, 0.1f, 0.5f, 2.0f}) {
        bool brute = false;
        for (const auto& p : pts) brute |= (p - x).squaredNorm() < r * r;
        ASSERT_EQ(map.any_within(x, r), brute) << "r=" << r << " round " << round;
      }
    }
    map.commit();
  }
  EXPECT_EQ(map.size(), static_cast<std::int64_t>(pts.size()));
  Neighbours nb;
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector3f x = pts[static_cast<std::size_t>(q * 7) % pts.size()] + random_unit(rng) * 0.2f;
    for (const float maxd : {0.3f, 1.0f, 5.0f}) {
      for (const int k : {1, 15}) {
        std::vector<float> d;
        for (const auto& p : pts) {
          const float s = (p - x).squaredNorm();
          if (s <= maxd * maxd) d.push_back(s);
        }
        std::sort(d.begin(), d.end());
        map.knn(x, k, maxd, 0.1f, nb);
        ASSERT_EQ(nb.count, std::min<int>(k, static_cast<int>(d.size())));
        for (int j = 0; j < nb.count; ++j)
          ASSERT_FLOAT_EQ(nb.sq_distance[static_cast<std::size_t>(j)], d[static_cast<std::size_t>(j)]) << "k=" << k;
      }
    }
  }
}

// The ball walk (neighbour queries, dirty marking) visits every point within the radius, only points of voxels
// that meet the ball, and clearly fewer than the walk over the ball's bounding cube; a clip may shrink the ball
// per block.
TEST(LocalMap, BallWalkCoversTheBallAndLittleMore) {
  WILN_SEEDED_RNG();
  const GridGeometry g = GridGeometry::make(20.0, 0.1);
  LocalMap map(g);
  const auto pts = random_points(rng, 6000);
  for (const auto& p : pts) {
    MapPoint mp;
    mp.position = p;
    map.append(mp);
  }
  map.commit();
  std::uniform_real_distribution<float> radius(0.05f, 3.0f);
  std::int64_t in_ball = 0, in_cube = 0;
  for (int q = 0; q < 400; ++q) {
    Eigen::Vector3f c = pts[static_cast<std::size_t>(q * 13) % pts.size()] + random_unit(rng) * 0.3f;
    if (q % 4 == 0) c = (c / static_cast<float>(g.voxel_size)).array().round() * static_cast<float>(g.voxel_size);  // on voxel corners
    const float r = radius(rng);
    const bool shrink = q % 5 == 0;  // the clip halves the radius in every block
    const float r_eff = shrink ? 0.5f * r : r;
    std::vector<const MapPoint*> seen;
    map.for_each_run_in_ball(
        c, r,
        [&](const Block&, const Eigen::Vector3i&, const Eigen::Vector3i&, float& rb) {
          if (shrink) rb = 0.5f * rb;
          return true;
        },
        [&](const Block& b, std::uint32_t first, std::uint32_t last) {
          for (std::uint32_t i = first; i < last; ++i) seen.push_back(&b.points[i]);
          return true;
        });
    std::sort(seen.begin(), seen.end());
    ASSERT_TRUE(std::adjacent_find(seen.begin(), seen.end()) == seen.end()) << "a point visited twice";
    for (const MapPoint* m : seen) {
      // Its voxel meets the ball.
      const Eigen::Vector3f lo = g.voxel_of(m->position).cast<float>() * static_cast<float>(g.voxel_size);
      const Eigen::AlignedBox3f voxel(lo, lo + Eigen::Vector3f::Constant(static_cast<float>(g.voxel_size)));
      ASSERT_LE(voxel.exteriorDistance(c), r_eff * (1 + 1e-5f) + 1e-5f) << "q " << q;
    }
    map.for_each_in_box(c - Eigen::Vector3f::Constant(r_eff), c + Eigen::Vector3f::Constant(r_eff), [&](const MapPoint& m) {
      ++in_cube;
      if ((m.position - c).norm() <= r_eff) {
        ASSERT_TRUE(std::binary_search(seen.begin(), seen.end(), &m)) << "missed a point in the ball, q " << q;
      }
    });
    in_ball += static_cast<std::int64_t>(seen.size());
  }
  // A ball is 52 % of its cube; voxel granularity adds a shell. Measured 0.64 on these points (1.0 without the cut).
  EXPECT_LT(static_cast<double>(in_ball), 0.8 * static_cast<double>(in_cube));
}

TEST(LocalMap, CellRoundTripIsBitExact) {
  WILN_SEEDED_RNG();
  const GridGeometry g = GridGeometry::make(20.0, 0.1);
  LocalMap map(g);
  std::uniform_real_distribution<float> u(0.001f, 19.999f), p01(0, 1);
  for (int i = 0; i < 3000; ++i) {
    MapPoint mp;
    mp.position = Eigen::Vector3f(u(rng) + 20, u(rng) - 40, u(rng));
    mp.normal = random_unit(rng);
    mp.observation = random_unit(rng);
    mp.probability_dynamic = p01(rng);
    mp.knn_radius = p01(rng);
    mp.normal_valid = i % 5 ? 1 : 0;
    map.append(mp);
  }
  map.commit();
  ASSERT_EQ(map.cell_count(), 1u);
  const CellKey key{1, -2, 0};
  const Cell* c = map.find_cell(key);
  ASSERT_NE(c, nullptr);
  const PointCloud cloud = LocalMap::to_cloud(*c);
  auto back = LocalMap::cell_from_cloud(g, key, cloud, 0.6f, 1.0f);
  const PointCloud again = LocalMap::to_cloud(*back);
  ASSERT_EQ(again.size(), cloud.size());
  EXPECT_EQ(again.points(), cloud.points());
  for (const auto& d : cloud.descriptors()) EXPECT_EQ(again.descriptor(d.name), d.data) << d.name;
  EXPECT_EQ(LocalMap::checksum(again), LocalMap::checksum(cloud));
}

TEST(LocalMap, StoredCellErrorsNameTheCell) {
  const GridGeometry g = GridGeometry::make(20.0, 0.1);
  PointCloud c(2);
  c.points() << 1, 25, 2, 2, 3, 3;  // the second point belongs to cell (1, 0, 0)
  try {
    LocalMap::cell_from_cloud(g, CellKey{0, 0, 0}, c, 0.6f, 1.0f);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("(0, 0, 0)"), std::string::npos) << e.what();
  }
  c.points() << 1, std::numeric_limits<float>::quiet_NaN(), 2, 2, 3, 3;
  EXPECT_THROW(LocalMap::cell_from_cloud(g, CellKey{0, 0, 0}, c, 0.6f, 1.0f), Error);
  LocalMap map(g);
  MapPoint nan;
  nan.position = Eigen::Vector3f(std::numeric_limits<float>::infinity(), 0, 0);
  EXPECT_THROW(map.append(nan), Error);
}

// Insertion rule (report §3.3): a point enters only if its nearest map point is at least ρ away.
TEST(Insertion, RespectsRhoExactly) {
  WILN_SEEDED_RNG();
  MappingConfig cfg = quiet_config();
  const double rho = cfg.min_distance_new_point;
  Mapper mapper(cfg, std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  // Anchors 1 m apart, away from the sensor.
  const int n = 200;
  PointCloud anchors(n);
  for (int i = 0; i < n; ++i) anchors.points().col(i) = Eigen::Vector3f(5.0f + static_cast<float>(i % 20), static_cast<float>(i / 20) - 5.0f, 1.0f);
  auto st = mapper.update(anchors, Isometry3::Identity());
  ASSERT_EQ(st.inserted, n);
  const float delta = 1e-3f;
  PointCloud probe(2 * n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f a = anchors.point(i);
    probe.points().col(2 * i) = a + random_unit(rng) * static_cast<float>(rho - delta);      // rejected
    probe.points().col(2 * i + 1) = a + random_unit(rng) * static_cast<float>(rho + delta);  // accepted
  }
  // Some ρ+δ probes of neighbouring anchors could be closer than ρ to each other only if anchors were < 2ρ
  // apart; they are 1 m apart, so exactly n probes enter.
  st = mapper.update(probe, Isometry3::Identity());
  EXPECT_EQ(st.inserted, n);
  const PointCloud m = mapper.local_map_cloud();
  ASSERT_EQ(m.size(), 2 * n);
  for (int i = 0; i < n; ++i) {
    bool has_far = false, has_near = false;
    for (Eigen::Index j = 0; j < m.size(); ++j) {
      has_far |= m.point(j) == probe.point(2 * i + 1);
      has_near |= m.point(j) == probe.point(2 * i);
    }
    EXPECT_TRUE(has_far) << i;
    EXPECT_FALSE(has_near) << i;
  }
}

TEST(Insertion, PointsOfOneScanAreRhoApartToo) {
  MappingConfig cfg = quiet_config();
  Mapper mapper(cfg, std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  // A dense line: 1 cm spacing over 2 m → ρ = 0.1 keeps one point per 10 cm (greedy in scan order).
  PointCloud line(201);
  for (int i = 0; i <= 200; ++i) line.points().col(i) = Eigen::Vector3f(5.0f + 0.01f * static_cast<float>(i), 0, 1);
  const auto st = mapper.update(line, Isometry3::Identity());
  const PointCloud m = mapper.local_map_cloud();
  EXPECT_EQ(st.inserted, m.size());
  for (Eigen::Index i = 0; i < m.size(); ++i)
    for (Eigen::Index j = i + 1; j < m.size(); ++j)
      EXPECT_GE((m.point(i) - m.point(j)).norm(), cfg.min_distance_new_point - 1e-6);
  EXPECT_GE(m.size(), 17);
  EXPECT_LE(m.size(), 21);
}

// The occupancy early-out of run_range: any_occupied(v0, v1) is true exactly when a voxel among v0 … v1 holds a
// point, for ranges within one occupancy word and across two.
TEST(LocalMap, AnyOccupiedMatchesBruteForce) {
  WILN_SEEDED_RNG();
  const int n = 10, voxels = n * n * n;
  std::uniform_int_distribution<int> voxel(0, voxels - 1), len(0, 19);
  for (int round = 0; round < 20; ++round) {
    Block b;
    std::vector<bool> occupied(static_cast<std::size_t>(voxels), false);
    for (int i = 0; i < 60; ++i) {
      MapPoint p;
      p.voxel = static_cast<std::uint16_t>(voxel(rng));
      occupied[p.voxel] = true;
      b.points.push_back(p);
    }
    b.rebuild(n);
    for (int q = 0; q < 2000; ++q) {
      const int v0 = voxel(rng), v1 = std::min(voxels - 1, v0 + len(rng));
      bool expected = false;
      for (int v = v0; v <= v1; ++v) expected = expected || occupied[static_cast<std::size_t>(v)];
      ASSERT_EQ(b.any_occupied(v0, v1), expected) << v0 << " … " << v1;
      const auto [first, last] = b.run_range(v0, v1);
      ASSERT_EQ(first < last, expected);
    }
  }
}

// The column bitmap: for_each_column lists exactly the occupied (x, y) columns of a range, in order, across the
// bitmap's 64-bit words (n = 10: 100 columns in two words), and stops when told to.
TEST(LocalMap, ColumnBitmapMatchesBruteForce) {
  WILN_SEEDED_RNG();
  for (const int n : {10, 12}) {
    const int voxels = n * n * n;
    std::uniform_int_distribution<int> voxel(0, voxels - 1), coord(0, n - 1), count(1, 80);
    for (int round = 0; round < 20; ++round) {
      Block b;
      std::vector<bool> column(static_cast<std::size_t>(n * n), false);
      const int points = count(rng);
      for (int i = 0; i < points; ++i) {
        MapPoint p;
        p.voxel = static_cast<std::uint16_t>(voxel(rng));
        column[static_cast<std::size_t>(p.voxel / n)] = true;
        b.points.push_back(p);
      }
      b.rebuild(n);
      for (int q = 0; q < 500; ++q) {
        const int x = coord(rng), ya = coord(rng), yb = coord(rng);
        const int y0 = std::min(ya, yb), y1 = std::max(ya, yb);
        std::vector<int> expected, got;
        for (int y = y0; y <= y1; ++y)
          if (column[static_cast<std::size_t>(x * n + y)]) expected.push_back(y);
        ASSERT_TRUE(b.for_each_column(x, y0, y1, n, [&](int y) {
          got.push_back(y);
          return true;
        }));
        ASSERT_EQ(got, expected) << "n " << n << " x " << x << " y " << y0 << " … " << y1;
        if (!expected.empty()) {  // stops at the first when told to
          got.clear();
          ASSERT_FALSE(b.for_each_column(x, y0, y1, n, [&](int y) {
            got.push_back(y);
            return false;
          }));
          ASSERT_EQ(got, std::vector<int>{expected.front()});
        }
      }
    }
  }
}

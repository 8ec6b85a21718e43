// Voxel manager (report §3.3, Fig. 4; ALGORITHMS.md §5): the window rule against a brute-force reference at
// every step of a long path, loaded cells always as the rule says, nothing lost or duplicated across unload /
// load cycles, repeat only reads, worker errors reach the caller.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <random>
#include <set>

#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/mapping/cell_window.hpp"
#include "wiln/mapping/mapper.hpp"
#include "wiln/mapping/voxel_manager.hpp"

using namespace wiln;
using namespace wiln::mapping;

namespace {

// The rule written out plainly: per axis and per bound, the index follows the sensor only after moving by at
// least 2; loaded = [inf − 2, sup + 2].
struct BruteWindow {
  double v, r;
  bool init = false;
  int inf[3] = {0, 0, 0}, sup[3] = {0, 0, 0};
  void step(const Eigen::Vector3d& p) {
    for (int a = 0; a < 3; ++a) {
      const int i = static_cast<int>(std::ceil((p[a] - r) / v - 1.0));
      const int s = static_cast<int>(std::floor((p[a] + r) / v));
      if (!init || std::abs(i - inf[a]) >= 2) inf[a] = i;
      if (!init || std::abs(s - sup[a]) >= 2) sup[a] = s;
    }
    init = true;
  }
  bool contains(const CellKey& k) const {
    const int c[3] = {k.i, k.j, k.k};
    for (int a = 0; a < 3; ++a)
      if (c[a] < inf[a] - 2 || c[a] > sup[a] + 2) return false;
    return true;
  }
};

// A long wandering path out (curves, hills), then back over itself with a lateral offset (cells are unloaded
// and loaded again).
std::vector<Eigen::Vector3d> long_path(std::mt19937_64& rng, double length, double step) {
  std::normal_distribution<double> turn(0, 0.08);
  std::vector<Eigen::Vector3d> out;
  double x = 0, y = 0, yaw = 0;
  for (double s = 0; s < length / 2; s += step) {
    // Mean-reverting heading: the path wanders but keeps going (a free random walk sometimes curls up on
    // itself, and then the local window holds most of the map, which is not what the RAM bound is about).
    yaw += turn(rng) - 0.05 * yaw;
    x += step * std::cos(yaw);
    y += step * std::sin(yaw);
    out.emplace_back(x, y, 8.0 * std::sin(s / 150.0));
  }
  std::vector<Eigen::Vector3d> p = out;
  for (auto it = out.rbegin(); it != out.rend(); ++it) p.push_back(*it + Eigen::Vector3d(3.0, -2.0, 0.5));
  return p;
}

// A teach along `path` with 40 random points around each pose (±30 m, flat); `before(s)` runs before step s.
// Returns the points inserted.
std::int64_t teach_random_scans(Mapper& teach, const std::vector<Eigen::Vector3d>& path, std::mt19937_64& rng,
                                const std::function<void(std::size_t)>& before = {}) {
  std::uniform_real_distribution<float> u(-30, 30);
  std::int64_t total = 0;
  for (std::size_t s = 0; s < path.size(); ++s) {
    if (before) before(s);
    PointCloud scan(40);
    for (int k = 0; k < 40; ++k) scan.points().col(k) = Eigen::Vector3f(u(rng), u(rng), u(rng) * 0.2f);
    total += teach.update(scan, Isometry3(Eigen::Translation3d(path[s]))).inserted;
  }
  return total;
}

MappingConfig vm_config() {
  MappingConfig c;
  c.dynamic_filter.enabled = false;
  c.reference.background = false;
  c.input_filters.clear();
  return c;
}

}  // namespace

TEST(CellWindow, MatchesTheRuleAlongAPath) {
  WILN_SEEDED_RNG();
  CellWindow w(20.0, 80.0);
  BruteWindow b{20.0, 80.0};
  int changes = 0;
  for (const auto& p : long_path(rng, 3000, 0.5)) {
    changes += w.update(p);
    b.step(p);
    for (int a = 0; a < 3; ++a) {
      ASSERT_EQ(w.inf()[static_cast<std::size_t>(a)], b.inf[a]);
      ASSERT_EQ(w.sup()[static_cast<std::size_t>(a)], b.sup[a]);
    }
  }
  EXPECT_GT(changes, 50);
  // The window always covers the sensor range: every point within r of the sensor is in a loaded cell.
  CellWindow w2(20.0, 80.0);
  for (const auto& p : long_path(rng, 2000, 0.7)) {
    w2.update(p);
    const CellRange r = w2.range();
    for (const Eigen::Vector3d& d : {Eigen::Vector3d(80, 0, 0), Eigen::Vector3d(-80, 0, 0), Eigen::Vector3d(0, 80, 0),
                                    Eigen::Vector3d(0, -80, 0), Eigen::Vector3d(0, 0, 80), Eigen::Vector3d(0, 0, -80)}) {
      const Eigen::Vector3d q = p + d;
      ASSERT_TRUE(r.contains(CellKey{static_cast<int>(std::floor(q.x() / 20)), static_cast<int>(std::floor(q.y() / 20)),
                                     static_cast<int>(std::floor(q.z() / 20))}));
    }
  }
  // Oscillating on a border loads nothing after the first window.
  CellWindow w3(20.0, 80.0);
  w3.update(Eigen::Vector3d(19.9, 0, 0));
  for (int k = 0; k < 100; ++k) EXPECT_FALSE(w3.update(Eigen::Vector3d(k % 2 ? 20.1 : 19.9, 0, 0)));
}

// Teach along a long path with points everywhere: the loaded cells equal the rule's at every step, RAM holds
// nothing else, and at the end the global map has every point exactly once.
TEST(VoxelManager, LoadedCellsFollowTheRuleAndNothingIsLost) {
  WILN_SEEDED_RNG();
  const MappingConfig cfg = vm_config();
  auto storage = std::make_shared<InMemoryCellStorage>();
  VoxelManager vm(cfg, storage, MapMode::Teach);
  LocalMap map(GridGeometry::make(cfg.cell_size, cfg.min_distance_new_point));
  BruteWindow rule{cfg.cell_size, cfg.sensor_range};
  std::set<CellKey> all_cells;  // every cell that ever held a point
  std::uniform_real_distribution<double> u(-1, 1);
  std::int64_t inserted = 0;
  std::uint64_t checksum = 0;
  PointCloud inserted_cloud;
  const auto path = long_path(rng, 2500, 2.0);
  std::int64_t max_loaded = 0;
  for (std::size_t s = 0; s < path.size(); ++s) {
    const Eigen::Vector3d& p = path[s];
    vm.move_to(p, map);
    rule.step(p);
    vm.ensure_loaded(Eigen::AlignedBox3d(p.array() - cfg.sensor_range, p.array() + cfg.sensor_range), map);
    // New points within the sensor range (a grid of 1 m so that the same place visited twice adds nothing).
    PointCloud fresh(20);
    Eigen::Index nf = 0;
    for (int k = 0; k < 20; ++k) {
      Eigen::Vector3d q = p + Eigen::Vector3d(u(rng), u(rng), u(rng) * 0.3) * 70.0;
      q = q.array().round();
      const Eigen::Vector3f qf = q.cast<float>();
      if (map.any_within(qf, 0.1f)) continue;
      MapPoint mp;
      mp.position = qf;
      map.append(mp);
      fresh.points().col(nf++) = qf;
      all_cells.insert(map.cell_of(qf));
    }
    fresh.resize(nf);
    map.commit();
    inserted += nf;
    inserted_cloud.append(fresh);
    // Every few steps, let the worker finish and compare the loaded set with the rule.
    if (s % 5 == 0) {
      vm.wait_idle();
      vm.attach_loaded(map);
      std::set<CellKey> expected;
      for (const CellKey& k : all_cells)
        if (rule.contains(k)) expected.insert(k);
      const auto loaded = map.cell_keys();
      const std::set<CellKey> got(loaded.begin(), loaded.end());
      ASSERT_EQ(got, expected) << "step " << s;
      max_loaded = std::max<std::int64_t>(max_loaded, map.size());
    }
  }
  vm.flush(map);
  EXPECT_GT(vm.stats().cells_unloaded, 100);
  EXPECT_GT(vm.stats().cells_loaded, 10);  // the path comes back over its start
  // Global map = local + stored not loaded: every point exactly once.
  std::set<CellKey> loaded;
  for (const CellKey& k : map.cell_keys()) loaded.insert(k);
  PointCloud global = map.to_cloud();
  global.append(vm.read_stored(loaded));
  checksum = LocalMap::checksum(inserted_cloud);
  EXPECT_EQ(global.size(), inserted);
  EXPECT_EQ(LocalMap::checksum(global), checksum);
  // RAM held a fraction of the map.
  EXPECT_LT(max_loaded, inserted / 3);
}

TEST(VoxelManager, RepeatOnlyReadsAndFollowsTheRule) {
  WILN_SEEDED_RNG();
  const MappingConfig cfg = vm_config();
  auto storage = std::make_shared<InMemoryCellStorage>();
  const auto path = long_path(rng, 1500, 1.5);
  std::int64_t total = 0;
  {
    Mapper teach(cfg, storage, MapMode::Teach);
    total = teach_random_scans(teach, path, rng);
    teach.flush();
  }
  ASSERT_EQ(storage->points(), total);
  const std::int64_t writes = storage->writes();
  storage->set_writable(false);
  Mapper repeat(cfg, storage, MapMode::Repeat);
  BruteWindow rule{cfg.cell_size, cfg.sensor_range};
  const auto stored = storage->contents();
  for (std::size_t s = 0; s < path.size(); s += 3) {
    repeat.localize(Isometry3(Eigen::Translation3d(path[s])));
    rule.step(path[s]);
    repeat.sync();
    std::set<CellKey> expected;
    for (const auto& kv : stored)
      if (rule.contains(kv.first)) expected.insert(kv.first);
    const auto keys = repeat.local_map_for_testing().cell_keys();
    ASSERT_EQ(std::set<CellKey>(keys.begin(), keys.end()), expected) << "step " << s;
    ASSERT_TRUE(repeat.reference() || expected.empty());
  }
  EXPECT_EQ(storage->writes(), writes);
  EXPECT_THROW(repeat.update(PointCloud(), Isometry3::Identity()), Error);
  EXPECT_THROW(repeat.flush(), Error);
  EXPECT_EQ(repeat.global_map().size(), total);
}

namespace {
class FailingStorage : public InMemoryCellStorage {
 public:
  void write(const std::vector<std::pair<CellKey, const PointCloud*>>&) override {
    throw Error("disk full (simulated)");
  }
};

// Writes fail while `fail` is set (another process holding the database's write lock, a full disk).
class FlakyStorage : public InMemoryCellStorage {
 public:
  std::atomic<bool> fail{false};
  void write(const std::vector<std::pair<CellKey, const PointCloud*>>& cells) override {
    if (fail) throw Error("database is locked (simulated)");
    InMemoryCellStorage::write(cells);
  }
};
}  // namespace

TEST(VoxelManager, WorkerErrorsReachTheCaller) {
  const MappingConfig cfg = vm_config();
  Mapper mapper(cfg, std::make_shared<FailingStorage>(), MapMode::Teach);
  PointCloud scan(1);
  scan.points().col(0) = Eigen::Vector3f(5, 0, 0);
  mapper.update(scan, Isometry3::Identity());
  try {
    mapper.flush();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("disk full"), std::string::npos) << e.what();
  }
  // Not sticky for writes: mapping goes on (the cells wait in memory), and every flush reports it again.
  EXPECT_NO_THROW(mapper.update(scan, Isometry3(Eigen::Translation3d(500, 0, 0))));
  EXPECT_GT(mapper.voxel_stats().write_failures, 0);
  EXPECT_THROW(mapper.flush(), Error);
}

// Writes fail for half of a drive that goes out and comes back over itself: nothing is lost or duplicated —
// cells that could not be written wait in memory, come back into the map when the window returns to them, and
// are stored once the storage works again.
TEST(VoxelManager, AFailedWriteLosesNothing) {
  WILN_SEEDED_RNG();
  const MappingConfig cfg = vm_config();
  auto storage = std::make_shared<FlakyStorage>();
  const auto path = long_path(rng, 1500, 1.5);
  Mapper teach(cfg, storage, MapMode::Teach);
  std::int64_t most_unwritten = 0;
  const std::int64_t total = teach_random_scans(teach, path, rng, [&](std::size_t s) {
    most_unwritten = std::max(most_unwritten, teach.voxel_stats().cells_unwritten);
    storage->fail = s > path.size() / 4 && s < path.size() * 3 / 4;
  });
  EXPECT_GT(teach.voxel_stats().write_failures, 0);
  EXPECT_GT(most_unwritten, 5);
  storage->fail = true;
  try {
    teach.flush();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("database is locked"), std::string::npos) << e.what();
  }
  storage->fail = false;
  teach.flush();
  EXPECT_EQ(teach.voxel_stats().cells_unwritten, 0);
  EXPECT_EQ(storage->points(), total);  // the whole map is stored, each point once
  EXPECT_EQ(teach.global_map().size(), total);
}

TEST(VoxelManager, TeachRefusesReadOnlyStorage) {
  EXPECT_THROW(Mapper(vm_config(), std::make_shared<InMemoryCellStorage>(false), MapMode::Teach), Error);
}

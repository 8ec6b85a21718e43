// When the mapper asks for a new ICP reference snapshot (mapping.reference.rebuild_every): one rule whatever
// the update condition — the map's changes reach the snapshot at most rebuild_every sweeps late, and no sooner
// than that unless cells were loaded or the sensor moved rebuild_distance.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "synthetic_scans.hpp"
#include "test_support.hpp"
#include "wiln/mapping/mapper.hpp"

using namespace wiln;
using namespace wiln::mapping;

namespace {

struct Drive {
  std::set<std::uint64_t> snapshot_versions;  // distinct snapshots seen after each sweep (one per build)
  int updates = 0;
  int worst_lag = 0;  // sweeps during which the snapshot missed a map change
};

// A 48-sweep teach through the yard, 0.25 m per sweep, synchronous builds so that what was requested is built.
Drive drive(UpdateCondition condition, double value, int rebuild_every) {
  MappingConfig c;
  c.reference.background = false;
  c.input_filters.clear();
  c.dynamic_filter.enabled = false;
  c.update_condition = condition;
  c.update_value = value;
  c.reference.rebuild_every = rebuild_every;
  Mapper mapper(c, std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  const test::Scene scene = test::yard_scene();
  std::mt19937_64 rng(3);
  test::ScanOptions so;
  so.azimuth_step_deg = 1.0;
  Drive d;
  int lag = 0;
  for (int i = 0; i < 48; ++i) {
    const Isometry3 T = test::pose_xyz_yaw(-10.0 + 0.25 * i, 0.5, 1.0, 0.0);
    const auto st = mapper.update(test::scan_scene(scene, T, rng, so), T, 1.0);
    d.updates += st.updated;
    const ReferenceSnapshot snap = mapper.reference_snapshot();
    d.snapshot_versions.insert(snap.version);
    lag = snap.version == mapper.map_version() ? 0 : lag + 1;
    d.worst_lag = std::max(d.worst_lag, lag);
  }
  return d;
}

}  // namespace

TEST(ReferenceRequests, EveryScanUpdatesRebuildEveryNSweeps) {
  const Drive d = drive(UpdateCondition::EveryScan, 0.0, 4);
  EXPECT_EQ(d.updates, 48);
  // The first sweep, then one every 4 (no cell loads: the yard lies in the first window).
  EXPECT_NEAR(static_cast<double>(d.snapshot_versions.size()), 1 + 47 / 4, 1.0);
  EXPECT_LE(d.worst_lag, 3);
  const Drive every = drive(UpdateCondition::EveryScan, 0.0, 1);
  EXPECT_EQ(every.snapshot_versions.size(), 48u);
  EXPECT_EQ(every.worst_lag, 0);
}

TEST(ReferenceRequests, SparseUpdatesAreThrottledTheSameWay) {
  // An update every ≈ 0.5 m (every other sweep): with rebuild_every 4, a snapshot every 4 sweeps, not one after
  // every update; the lag stays bounded the same way.
  const Drive d = drive(UpdateCondition::Distance, 0.4, 4);
  EXPECT_GE(d.updates, 20);
  EXPECT_LE(d.updates, 28);
  EXPECT_LE(static_cast<double>(d.snapshot_versions.size()), 2 + 47 / 4);
  EXPECT_LT(d.snapshot_versions.size(), static_cast<std::size_t>(d.updates));
  EXPECT_LE(d.worst_lag, 3);
}

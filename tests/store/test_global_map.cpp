// The stored part of the global map (ALGORITHMS.md §5): cells merged, limited to a region, minus the cells
// of the local map.
#include <gtest/gtest.h>

#include "store_fixtures.hpp"
#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/store/cell_codec.hpp"
#include "wiln/store/global_map.hpp"

using namespace wiln;
using namespace wiln::store;

namespace {
struct Fixture {
  fixtures::TempDir dir;
  std::filesystem::path file = dir / "m.wiln";
  std::map<CellKey, PointCloud> cells;
  Fixture() {
    MapDatabase db(file, MapDatabase::Access::ReadWrite);
    db.create_map("m", MapMetadata{});
    for (int i = -2; i <= 2; ++i)
      for (int j = -1; j <= 1; ++j) {
        const CellKey k{i, j, 0};
        cells[k] = fixtures::make_cell(8, k, 1, 500 + 100 * (i + 2) + 10 * (j + 1));
        db.write_cell("m", k, cells[k]);
      }
  }
};
}  // namespace

TEST(GlobalMap, MergesEveryCellInKeyOrder) {
  Fixture f;
  const MapDatabase db(f.file, MapDatabase::Access::ReadOnly);
  GlobalMapStats st;
  const PointCloud g = load_global_map(db, "m", {}, &st);
  PointCloud expect;
  for (const auto& [k, c] : f.cells) expect.append(c);
  EXPECT_TRUE(bitwise_equal(g, expect));
  EXPECT_EQ(st.cells_read, 15);
  EXPECT_EQ(st.points, expect.size());
  EXPECT_TRUE(st.dropped_descriptors.empty());
}

TEST(GlobalMap, RegionAndExcludedCells) {
  Fixture f;
  const MapDatabase db(f.file, MapDatabase::Access::ReadOnly);
  GlobalMapOptions o;
  o.region = Region{-15.0, -5.0, 25.0, 12.5};
  o.exclude = {{0, 0, 0}};
  GlobalMapStats st;
  const PointCloud g = load_global_map(db, "m", o, &st);
  Eigen::Index expect = 0;
  for (const auto& [k, c] : f.cells) {
    if (k == CellKey{0, 0, 0}) continue;
    for (Eigen::Index n = 0; n < c.size(); ++n) expect += o.region->contains(c.point(n).x(), c.point(n).y());
  }
  EXPECT_EQ(g.size(), expect);
  ASSERT_GT(expect, 0);
  for (Eigen::Index n = 0; n < g.size(); ++n) ASSERT_TRUE(o.region->contains(g.point(n).x(), g.point(n).y()));
  EXPECT_EQ(st.cells_excluded, 1);
  // x ∈ [−15, 25] meets i = −1, 0, 1 (cells of 20 m); y ∈ [−5, 12.5] meets j = −1, 0. Of those 6, (0,0,0) is
  // excluded: 5 read, 15 − 1 − 5 = 9 skipped by their stored bounding box.
  EXPECT_EQ(st.cells_outside_region, 9);
  EXPECT_EQ(st.cells_read, 5);
}

TEST(GlobalMap, DescriptorsNotInEveryCellAreDroppedAndNamed) {
  Fixture f;
  {
    MapDatabase db(f.file, MapDatabase::Access::ReadWrite);
    PointCloud c = f.cells.at({1, 1, 0});
    c.add_descriptor("intensity", 1, 3.0f);
    c.remove_descriptor("tag");
    db.write_cell("m", {1, 1, 0}, c);
  }
  const MapDatabase db(f.file, MapDatabase::Access::ReadOnly);
  GlobalMapStats st;
  const PointCloud g = load_global_map(db, "m", {}, &st);
  EXPECT_EQ(st.dropped_descriptors, (std::vector<std::string>{"intensity", "tag"}));
  EXPECT_TRUE(g.has(descriptor::kNormals));
  EXPECT_TRUE(g.find(descriptor::kNormals)->is_direction);
  EXPECT_FALSE(g.has("tag"));
}

TEST(GlobalMap, ParseRegion) {
  const Region r = parse_region("-10.5,2,30,4e1");
  EXPECT_EQ(r.x_min, -10.5);
  EXPECT_EQ(r.y_max, 40.0);
  for (const std::string bad : {"1,2,3", "1,2,3,4,5", "a,2,3,4", "1,2,3,nan", "5,0,1,1", "0,5,1,1", "1,2,3,4,", ""}) {
    try {
      parse_region(bad);
      ADD_FAILURE() << "'" << bad << "' accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("region"), std::string::npos) << e.what();
    }
  }
}

TEST(GlobalMap, UnknownMapIsAnError) {
  Fixture f;
  const MapDatabase db(f.file, MapDatabase::Access::ReadOnly);
  EXPECT_THROW(load_global_map(db, "nope"), Error);
}

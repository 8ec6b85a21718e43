// `wiln map info|export|check` end to end: listings, exports that read back, exit codes (0 sound, 1 damaged,
// 2 unopenable / usage), and a database left by a writer killed with SIGKILL passing `wiln map check`.
#include <gtest/gtest.h>

#include "cli_run.hpp"

#include <array>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>

#include "../store/store_fixtures.hpp"
#include "../store/writer_process.hpp"
#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/store/cell_codec.hpp"
#include "wiln/store/global_map.hpp"
#include "wiln/store/map_database.hpp"

using namespace wiln;
using namespace wiln::store;

namespace {

using Out = wiln::test::CliOutput;
using wiln::test::has;
Out wiln_run(const std::string& args) { return wiln::test::run_cli(WILN_BINARY, args); }

struct MapFixture {
  fixtures::TempDir dir;
  std::filesystem::path file = dir / "maps.wiln";
  std::int64_t forest_points = 0;
  MapFixture() {
    MapDatabase db(file, MapDatabase::Access::ReadWrite);
    MapMetadata m;
    m.sensor = "Robosense RS-32 (simulated)";
    m.config_yaml = "mapping:\n  cell_size: 20.0\n";
    m.extra = {{"weather", "snowfall"}};
    db.create_map("forest", m);
    db.create_map("road", MapMetadata{});
    for (int i = -1; i <= 1; ++i)
      for (int j = 0; j <= 1; ++j) {
        const PointCloud c = fixtures::make_cell(3, {i, j, 0}, 1, 1000 + 100 * i + 10 * j);
        forest_points += c.size();
        db.write_cell("forest", {i, j, 0}, c);
      }
    db.write_cell("road", {5, 5, 0}, fixtures::make_cell(3, {5, 5, 0}, 1, 321));
    db.write_trajectory("forest", "path", fixtures::make_trajectory(3, 400));
  }
  std::string db() const { return file.string(); }
};

}  // namespace

TEST(CliMap, InfoListsMapsAndDescribesOne) {
  MapFixture f;
  const Out all = wiln_run("map info " + f.db());
  ASSERT_EQ(all.status, 0) << all.text;
  EXPECT_TRUE(has(all, "format 1")) << all.text;
  EXPECT_TRUE(has(all, "2 maps")) << all.text;
  EXPECT_TRUE(has(all, "map 'forest': 6 cells")) << all.text;
  EXPECT_TRUE(has(all, "map 'road': 1 cells, 321 points")) << all.text;
  EXPECT_TRUE(has(all, "trajectory 'path': 400 poses")) << all.text;

  const Out one = wiln_run("map info " + f.db() + " forest");
  ASSERT_EQ(one.status, 0) << one.text;
  EXPECT_TRUE(has(one, "keys i -1..1, j 0..1, k 0..0")) << one.text;
  EXPECT_TRUE(has(one, "extent       x -19.")) << one.text;  // cell i = −1 spans −20 … 0 m
  EXPECT_TRUE(has(one, "normals (3, direction)")) << one.text;
  EXPECT_TRUE(has(one, "weather = snowfall")) << one.text;
  EXPECT_TRUE(has(one, "Robosense RS-32")) << one.text;
  EXPECT_TRUE(has(one, "2 lines (--config prints it)")) << one.text;

  const Out cfg = wiln_run("map info " + f.db() + " forest --config");
  EXPECT_TRUE(has(cfg, "  cell_size: 20.0")) << cfg.text;

  const Out json = wiln_run("map info " + f.db() + " forest --json");
  ASSERT_EQ(json.status, 0) << json.text;
  EXPECT_TRUE(has(json, "\"cells\": 6")) << json.text;
  EXPECT_TRUE(has(json, "\"points\": " + std::to_string(f.forest_points))) << json.text;
  EXPECT_TRUE(has(json, "\"cell_keys\": {\"min\": [-1, 0, 0], \"max\": [1, 1, 0]}")) << json.text;
  EXPECT_TRUE(has(json, "\"poses\": 400")) << json.text;

  const Out unknown = wiln_run("map info " + f.db() + " nope");
  EXPECT_EQ(unknown.status, 2) << unknown.text;
  EXPECT_TRUE(has(unknown, "no map named 'nope' (maps: forest, road)")) << unknown.text;
}

TEST(CliMap, ExportWritesTheGlobalMapThatReadsBack) {
  MapFixture f;
  const auto ply = f.dir / "forest.ply";
  const Out r = wiln_run("map export " + f.db() + " forest --format ply --out " + ply.string());
  ASSERT_EQ(r.status, 0) << r.text;
  EXPECT_TRUE(has(r, "from 6 cells")) << r.text;
  const PointCloud back = io::read_cloud(ply);
  const MapDatabase db(f.file, MapDatabase::Access::ReadOnly);
  const PointCloud global = load_global_map(db, "forest");
  ASSERT_EQ(back.size(), f.forest_points);
  EXPECT_EQ(0, std::memcmp(back.points().data(), global.points().data(), sizeof(float) * 3 * global.size()));
  EXPECT_TRUE(back.has(descriptor::kNormals));

  // Region on x/y; PCD chosen from the extension.
  const Region region{-10, 5, 15, 30};
  const auto pcd = f.dir / "part.pcd";
  const Out rr = wiln_run("map export " + f.db() + " forest --region=-10,5,15,30 --out " + pcd.string());
  ASSERT_EQ(rr.status, 0) << rr.text;
  Eigen::Index inside = 0;
  for (Eigen::Index n = 0; n < global.size(); ++n) inside += region.contains(global.point(n).x(), global.point(n).y());
  const PointCloud part = io::read_cloud(pcd);
  EXPECT_EQ(part.size(), inside);
  EXPECT_GT(inside, 0);
  EXPECT_LT(inside, global.size());

  // Usage errors: exit 2 with the reason.
  const Out disagree = wiln_run("map export " + f.db() + " forest --format pcd --out " + (f.dir / "x.ply").string());
  EXPECT_EQ(disagree.status, 2);
  EXPECT_TRUE(has(disagree, "disagree")) << disagree.text;
  const Out bad_region = wiln_run("map export " + f.db() + " forest --region 1,2,3 --out " + (f.dir / "x.ply").string());
  EXPECT_EQ(bad_region.status, 2);
  EXPECT_TRUE(has(bad_region, "four numbers")) << bad_region.text;
  const Out empty = wiln_run("map export " + f.db() + " forest --region 1000,1000,1001,1001 --out " +
                             (f.dir / "x.ply").string());
  EXPECT_EQ(empty.status, 2);
  EXPECT_TRUE(has(empty, "no points in region")) << empty.text;
  EXPECT_FALSE(std::filesystem::exists(f.dir / "x.ply"));
}

TEST(CliMap, CheckExitCodes) {
  MapFixture f;
  const Out ok = wiln_run("map check " + f.db());
  EXPECT_EQ(ok.status, 0) << ok.text;
  EXPECT_TRUE(has(ok, "sound")) << ok.text;
  EXPECT_TRUE(has(ok, "7 cells and 1 trajectories")) << ok.text;

  fixtures::raw_edit_blob(f.file, "forest", {0, 1, 0}, [](std::vector<std::uint8_t>& b) {
    for (std::size_t at = b.size() / 2;; ++at) {  // the first flip that is real damage (see test_damage.cpp)
      b[at] ^= 0x10;
      try {
        decode_cell(b);
      } catch (const Error&) {
        return;
      }
      b[at] ^= 0x10;
    }
  });
  const Out bad = wiln_run("map check " + f.db());
  EXPECT_EQ(bad.status, 1) << bad.text;
  EXPECT_TRUE(has(bad, "damaged cell: map 'forest' cell (0,1,0)")) << bad.text;
  EXPECT_TRUE(has(bad, "DAMAGED: 1 of 7 cells")) << bad.text;
  // Reading the damaged cell (export) fails with the cell named; exit 2.
  const Out ex = wiln_run("map export " + f.db() + " forest --out " + (f.dir / "x.ply").string());
  EXPECT_EQ(ex.status, 2);
  EXPECT_TRUE(has(ex, "cell (0,1,0)")) << ex.text;

  std::ofstream(f.dir / "notes.txt") << "not a database\n";
  const Out text = wiln_run("map check " + (f.dir / "notes.txt").string());
  EXPECT_EQ(text.status, 2);
  EXPECT_TRUE(has(text, "a text file, not a wiln map database")) << text.text;
  const Out missing = wiln_run("map check " + (f.dir / "none.wiln").string());
  EXPECT_EQ(missing.status, 2);
  EXPECT_TRUE(has(missing, "no such file")) << missing.text;
  EXPECT_FALSE(std::filesystem::exists(f.dir / "none.wiln"));
}

TEST(CliMap, WriterKilledWithSigkillLeavesADatabaseThatPassesCheck) {
  WILN_SEEDED_RNG();
  fixtures::TempDir dir;
  const auto file = dir / "teach.wiln";
  { MapDatabase(file, MapDatabase::Access::ReadWrite).create_map("teach", MapMetadata{}); }
  for (int round = 0; round < 3; ++round) {
    fixtures::WriterProcess w(file.string(), "teach", rng(), 1000 * round, 1000000, 2000, 20000, round == 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(150 + rng() % 300));
    const int status = w.kill_now();
    ASSERT_TRUE(WIFSIGNALED(status)) << "writer ended on its own";
    std::size_t committed = 0;
    for (const auto v : w.reported()) committed += v >= 0;
    const Out check = wiln_run("map check " + file.string());
    EXPECT_EQ(check.status, 0) << check.text;
    EXPECT_TRUE(has(check, "sound")) << check.text;
    const Out info = wiln_run("map info " + file.string() + " teach --json");
    ASSERT_EQ(info.status, 0) << info.text;
    const auto at = info.text.find("\"cells\": ");
    ASSERT_NE(at, std::string::npos) << info.text;
    EXPECT_GE(std::stoll(info.text.substr(at + 9)), static_cast<long long>(committed > 0 ? 1 : 0)) << info.text;
  }
}

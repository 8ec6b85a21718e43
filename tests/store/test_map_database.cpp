// MapDatabase: maps, cells and trajectories round trip bit-exact across reopening; bad input is refused
// with messages naming the file, map and cell.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <optional>

#include "store_fixtures.hpp"
#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/store/cell_codec.hpp"
#include "wiln/store/map_database.hpp"

using namespace wiln;
using namespace wiln::store;
using fixtures::make_cell;
using fixtures::TempDir;

namespace {
MapMetadata meta(const std::string& sensor = "Robosense RS-32 (simulated)") {
  MapMetadata m;
  m.cell_size = 20.0;
  m.sensor = sensor;
  m.config_yaml = "mapping:\n  cell_size: 20.0\n";
  m.extra = {{"world_seed", "42"}, {"weather", "snowfall"}};
  return m;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(MapDatabase, MapsCellsAndTrajectoriesRoundTripBitExactAcrossReopen) {
  WILN_SEEDED_RNG();
  const std::uint64_t seed = rng();
  TempDir dir;
  const auto file = dir / "maps.wiln";
  std::map<std::string, std::map<CellKey, PointCloud>> written;
  std::map<std::string, ReferenceTrajectory> paths;
  {
    MapDatabase db(file, MapDatabase::Access::ReadWrite);
    for (const std::string name : {"forest A", "forest_b"}) {
      db.create_map(name, meta());
      for (int c = 0; c < 12; ++c) {
        const CellKey k{static_cast<int>(rng() % 11) - 5, static_cast<int>(rng() % 11) - 5, static_cast<int>(rng() % 3) - 1};
        written[name][k] = make_cell(seed, k, 1, 1 + static_cast<int>(rng() % 4000));
        db.write_cell(name, k, written[name][k]);
      }
      paths[name] = fixtures::make_trajectory(seed ^ name.size(), 500 + static_cast<int>(rng() % 1000));
      db.write_trajectory(name, "path", paths[name]);
      db.write_trajectory(name, "path_reversed", {paths[name].begin(), paths[name].begin() + 10});
    }
    // Rewriting a key replaces it.
    const CellKey k = written["forest_b"].begin()->first;
    written["forest_b"][k] = make_cell(seed, k, 2, 777);
    db.write_cell("forest_b", k, written["forest_b"][k]);
  }
  const MapDatabase db(file, MapDatabase::Access::ReadOnly);
  ASSERT_EQ(db.maps().size(), 2u);
  for (const auto& [name, cells] : written) {
    const MapInfo mi = db.info(name);
    EXPECT_EQ(mi.cells, static_cast<std::int64_t>(cells.size()));
    std::int64_t points = 0;
    for (const auto& [k, c] : cells) points += c.size();
    EXPECT_EQ(mi.points, points);
    EXPECT_GT(mi.bytes, 0);
    EXPECT_EQ(mi.metadata.sensor, "Robosense RS-32 (simulated)");
    EXPECT_EQ(mi.metadata.config_yaml, meta().config_yaml);
    EXPECT_EQ(mi.metadata.extra, meta().extra);
    EXPECT_EQ(mi.metadata.cell_size, 20.0);
    EXPECT_EQ(mi.created_utc.size(), 20u);  // 2025-01-31T12:34:56Z
    EXPECT_EQ(mi.trajectories, (std::vector<std::string>{"path", "path_reversed"}));
    std::vector<CellKey> keys;
    for (const auto& [k, c] : cells) {
      keys.push_back(k);
      const auto back = db.read_cell(name, k);
      ASSERT_TRUE(back.has_value());
      EXPECT_TRUE(bitwise_equal(*back, c)) << name << " cell " << k.i << "," << k.j << "," << k.k;
      EXPECT_EQ(db.cell_points(name, k), c.size());
    }
    EXPECT_EQ(db.cell_keys(name), keys);  // ordered by key
    const auto traj = db.read_trajectory(name, "path");
    EXPECT_TRUE(fixtures::bit_equal(traj, paths[name]));
    EXPECT_TRUE(std::signbit(traj.front().pose.translation().x()));  // −0 survives (ANY columns)
    const auto infos = db.trajectory_infos(name);
    ASSERT_EQ(infos.size(), 2u);
    double length = 0;
    for (std::size_t n = 1; n < paths[name].size(); ++n)
      length += (paths[name][n].pose.translation() - paths[name][n - 1].pose.translation()).norm();
    EXPECT_NEAR(infos[0].length, length, 1e-9);
    EXPECT_EQ(infos[0].poses, static_cast<std::int64_t>(paths[name].size()));
    EXPECT_EQ(infos[0].t_start, paths[name].front().t);
    EXPECT_EQ(infos[0].t_end, paths[name].back().t);
    EXPECT_EQ(infos[0].segments, paths[name].back().segment + 1);
  }
  EXPECT_FALSE(db.read_cell("forest A", {100, 100, 100}).has_value());
  EXPECT_EQ(db.cell_points("forest A", {100, 100, 100}), 0);
  const FileInfo fi = db.file_info();
  EXPECT_EQ(fi.format_version, kFormatVersion);
  EXPECT_EQ(fi.created_by.rfind("wiln", 0), 0u);
  EXPECT_TRUE(db.check().sound());
}

TEST(MapDatabase, CellEntriesHoldExactBoundingBoxes) {
  TempDir dir;
  MapDatabase db(dir / "m.wiln", MapDatabase::Access::ReadWrite);
  db.create_map("m", meta());
  const PointCloud c = make_cell(9, {3, -2, 0}, 1, 1000);
  db.write_cell("m", {3, -2, 0}, c);
  const auto entries = db.cell_entries("m");
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].points, 1000);
  EXPECT_EQ(entries[0].box.min(), Eigen::Vector3f(c.points().rowwise().minCoeff()));
  EXPECT_EQ(entries[0].box.max(), Eigen::Vector3f(c.points().rowwise().maxCoeff()));
  EXPECT_GE(entries[0].box.min().x(), 60.0f);
  EXPECT_LT(entries[0].box.max().x(), 80.0f);
}

TEST(MapDatabase, EmptyCloudErasesAndWriteCellsIsAllOrNothing) {
  TempDir dir;
  MapDatabase db(dir / "m.wiln", MapDatabase::Access::ReadWrite);
  db.create_map("m", meta());
  db.write_cell("m", {0, 0, 0}, make_cell(1, {0, 0, 0}, 1, 100));
  db.write_cell("m", {0, 0, 0}, PointCloud());
  EXPECT_FALSE(db.read_cell("m", {0, 0, 0}).has_value());
  db.write_cell("m", {1, 0, 0}, make_cell(1, {1, 0, 0}, 1, 100));
  db.erase_cell("m", {1, 0, 0});
  EXPECT_TRUE(db.cell_keys("m").empty());

  // A batch whose last cell is bad writes nothing (validated before the transaction).
  const PointCloud a = make_cell(1, {0, 0, 0}, 1, 100), b = make_cell(1, {1, 0, 0}, 1, 100);
  PointCloud bad = make_cell(1, {2, 0, 0}, 1, 100);
  bad.points()(1, 42) = std::numeric_limits<float>::quiet_NaN();
  const std::string e = error_of([&] { db.write_cells("m", {{{0, 0, 0}, &a}, {{1, 0, 0}, &b}, {{2, 0, 0}, &bad}}); });
  EXPECT_NE(e.find("cell (2,0,0)"), std::string::npos) << e;
  EXPECT_NE(e.find("point 42"), std::string::npos) << e;
  EXPECT_TRUE(db.cell_keys("m").empty());
  // A batch naming one key twice is refused.
  EXPECT_NE(error_of([&] { db.write_cells("m", {{{0, 0, 0}, &a}, {{0, 0, 0}, &b}}); }).find("twice"), std::string::npos);
  db.write_cells("m", {{{0, 0, 0}, &a}, {{1, 0, 0}, &b}});
  EXPECT_EQ(db.cell_keys("m").size(), 2u);
}

TEST(MapDatabase, ReplaceAndRemoveMaps) {
  TempDir dir;
  MapDatabase db(dir / "m.wiln", MapDatabase::Access::ReadWrite);
  db.create_map("a", meta());
  db.write_cell("a", {0, 0, 0}, make_cell(1, {0, 0, 0}, 1, 5000));
  db.write_trajectory("a", "path", fixtures::make_trajectory(1, 50));
  EXPECT_NE(error_of([&] { db.create_map("a", meta()); }).find("exists already"), std::string::npos);
  db.create_map("a", meta("Ouster OS1-64"), true);
  const MapInfo mi = db.info("a");
  EXPECT_EQ(mi.cells, 0);
  EXPECT_TRUE(mi.trajectories.empty());
  EXPECT_EQ(mi.metadata.sensor, "Ouster OS1-64");
  db.create_map("b", meta());
  db.remove_map("a");
  EXPECT_FALSE(db.has_map("a"));
  EXPECT_TRUE(db.has_map("b"));
  const std::string e = error_of([&] { db.info("a"); });
  EXPECT_NE(e.find("no map named 'a'"), std::string::npos) << e;
  EXPECT_NE(e.find("maps: b"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { db.remove_map("zzz"); }).find("no map named 'zzz'"), std::string::npos);
  EXPECT_NE(error_of([&] { db.write_cell("zzz", {}, make_cell(1, {}, 1, 10)); }).find("no map named 'zzz'"),
            std::string::npos);
  // The removed map's pages are given back (auto_vacuum = incremental).
  db.create_map("big", meta());
  for (int c = 0; c < 8; ++c) db.write_cell("big", {c, 0, 0}, make_cell(2, {c, 0, 0}, 1, 20000));
  EXPECT_TRUE(db.check().sound());
  db.remove_map("big");
  EXPECT_TRUE(db.check().sound());
}

TEST(MapDatabase, RenamingAMapTakesAnotherMapsPlaceInOneTransaction) {
  TempDir dir;
  MapDatabase db(dir / "m.wiln", MapDatabase::Access::ReadWrite);
  const PointCloud old_cell = make_cell(1, {0, 0, 0}, 1, 3000), new_cell = make_cell(2, {1, 0, 0}, 1, 4000);
  db.create_map("road", meta("old lidar"));
  db.write_cell("road", {0, 0, 0}, old_cell);
  db.write_trajectory("road", "path", fixtures::make_trajectory(1, 50));
  const std::string staging = MapDatabase::staging_name("road");
  db.create_map(staging, meta("new lidar"));
  db.write_cell(staging, {1, 0, 0}, new_cell);
  const ReferenceTrajectory new_path = fixtures::make_trajectory(2, 80);
  db.write_trajectory(staging, "path", new_path);
  // Without replace an existing name is refused, and nothing changes.
  EXPECT_NE(error_of([&] { db.rename_map(staging, "road"); }).find("exists already"), std::string::npos);
  EXPECT_EQ(db.info("road").metadata.sensor, "old lidar");
  EXPECT_TRUE(db.has_map(staging));
  db.rename_map(staging, "road", /*replace=*/true);
  EXPECT_FALSE(db.has_map(staging));
  ASSERT_EQ(db.maps().size(), 1u);
  const MapInfo mi = db.info("road");
  EXPECT_EQ(mi.metadata.sensor, "new lidar");
  EXPECT_EQ(mi.cells, 1);
  EXPECT_FALSE(db.read_cell("road", {0, 0, 0}));  // the old map's cells went with it
  EXPECT_TRUE(bitwise_equal(*db.read_cell("road", {1, 0, 0}), new_cell));
  EXPECT_TRUE(fixtures::bit_equal(db.read_trajectory("road", "path"), new_path));
  EXPECT_TRUE(db.check().sound());
  // A plain rename, a rename onto itself, an unknown map, a bad new name.
  db.rename_map("road", "trail");
  EXPECT_TRUE(db.has_map("trail"));
  EXPECT_FALSE(db.has_map("road"));
  db.rename_map("trail", "trail", true);
  EXPECT_EQ(db.info("trail").cells, 1);
  EXPECT_NE(error_of([&] { db.rename_map("zzz", "x"); }).find("no map named 'zzz'"), std::string::npos);
  EXPECT_NE(error_of([&] { db.rename_map("trail", " x"); }).find("starts or ends with a space"), std::string::npos);
  EXPECT_TRUE(db.has_map("trail"));
  // The longest name a map may have (256 bytes) can still be replaced through its staging name, which is longer.
  const std::string longest(256, 'L');
  db.create_map(longest, MapMetadata{});
  const std::string long_staging = db.name_to_build(longest, true);
  EXPECT_GT(long_staging.size(), 256u);
  db.create_map(long_staging, MapMetadata{});
  db.rename_map(long_staging, longest, true);
  EXPECT_TRUE(db.has_map(longest));
  EXPECT_FALSE(db.has_map(long_staging));
  EXPECT_NE(error_of([&] { db.create_map(std::string(257, 'L'), MapMetadata{}); }).find("longer than 256 bytes"),
            std::string::npos);
  EXPECT_NE(error_of([&] { db.create_map(MapDatabase::staging_name(std::string(257, 'L')), MapMetadata{}); })
                .find("longer than 256 bytes"),
            std::string::npos);
  db.remove_map(longest);
  // Ids are never handed out twice, even when the map with the largest id was removed (readers pin maps by id).
  db.create_map("first", MapMetadata{});
  db.create_map("last", MapMetadata{});
  const std::int64_t last_id = db.map_id("last");
  db.remove_map("last");
  db.create_map("last", MapMetadata{});
  EXPECT_GT(db.map_id("last"), last_id);
  const std::int64_t again = db.map_id("last");
  db.create_map("last", MapMetadata{}, /*replace=*/true);
  EXPECT_GT(db.map_id("last"), again);
  EXPECT_FALSE(db.find_map_id("nothing"));
  // Read-only access refuses it.
  MapDatabase ro(dir / "m.wiln", MapDatabase::Access::ReadOnly);
  EXPECT_THROW(ro.rename_map("trail", "x"), Error);
}

TEST(MapDatabase, RemovingAMapReturnsItsSpace) {
  TempDir dir;
  const auto file = dir / "m.wiln";
  std::uintmax_t with_big = 0;
  {
    MapDatabase db(file, MapDatabase::Access::ReadWrite);
    db.create_map("keep", meta());
    db.write_cell("keep", {0, 0, 0}, make_cell(1, {0, 0, 0}, 1, 1000));
    db.create_map("big", meta());
    for (int c = 0; c < 8; ++c) db.write_cell("big", {c, 0, 0}, make_cell(2, {c, 0, 0}, 1, 20000));
  }
  with_big = std::filesystem::file_size(file);
  {
    MapDatabase db(file, MapDatabase::Access::ReadWrite);
    db.remove_map("big");
  }
  const auto after = std::filesystem::file_size(file);
  EXPECT_LT(static_cast<double>(after), 0.2 * static_cast<double>(with_big)) << with_big << " -> " << after;
}

TEST(MapDatabase, MetadataUpdates) {
  TempDir dir;
  MapDatabase db(dir / "m.wiln", MapDatabase::Access::ReadWrite);
  db.create_map("m", meta());
  db.set_metadata("m", "weather", "rain");
  db.set_metadata("m", "operator", "O. G.");
  db.set_metadata("m", "sensor", "Velodyne VLP-16");
  const MapInfo mi = db.info("m");
  EXPECT_EQ(mi.metadata.extra.at("weather"), "rain");
  EXPECT_EQ(mi.metadata.extra.at("operator"), "O. G.");
  EXPECT_EQ(mi.metadata.sensor, "Velodyne VLP-16");
  EXPECT_NE(error_of([&] { db.set_metadata("m", "cell_size", "10"); }).find("fixed"), std::string::npos);
}

TEST(MapDatabase, BadNamesAndValuesAreRefused) {
  TempDir dir;
  MapDatabase db(dir / "m.wiln", MapDatabase::Access::ReadWrite);
  EXPECT_NE(error_of([&] { db.create_map("", meta()); }).find("empty"), std::string::npos);
  EXPECT_NE(error_of([&] { db.create_map("a\nb", meta()); }).find("control"), std::string::npos);
  MapMetadata m = meta();
  m.cell_size = std::nan("");
  EXPECT_NE(error_of([&] { db.create_map("x", m); }).find("cell_size"), std::string::npos);
  m.cell_size = -1;
  EXPECT_NE(error_of([&] { db.create_map("x", m); }).find("cell_size"), std::string::npos);
  EXPECT_FALSE(db.has_map("x"));
}

TEST(MapDatabase, InvalidTrajectoriesAreRefusedWithThePose) {
  TempDir dir;
  MapDatabase db(dir / "m.wiln", MapDatabase::Access::ReadWrite);
  db.create_map("m", meta());
  const ReferenceTrajectory good = fixtures::make_trajectory(3, 20);
  struct Case {
    const char* expect;
    std::function<void(ReferenceTrajectory&)> edit;
  };
  const std::vector<Case> cases{
      {"no poses", [](auto& t) { t.clear(); }},
      {"pose 5: time", [](auto& t) { t[5].t = t[4].t - 1; }},
      {"pose 3: non-finite", [](auto& t) { t[3].pose.translation().y() = std::nan(""); }},
      {"pose 2: non-finite", [](auto& t) { t[2].t = INFINITY; }},
      {"pose 7: rotation", [](auto& t) { t[7].pose.linear() *= 1.01; }},
      {"pose 7: rotation", [](auto& t) { t[7].pose.linear().col(0) *= -1; }},  // a reflection
      {"pose 1: last matrix row", [](auto& t) { t[1].pose.matrix()(3, 0) = 0.5; }},
      {"pose 4: direction", [](auto& t) { t[4].direction = 0; }},
      {"pose 6: segment decreases", [](auto& t) { t[6].segment = 0; t[5].segment = 1; }},
      {"pose 0: negative segment", [](auto& t) { t[0].segment = -1; }},
  };
  for (const auto& c : cases) {
    ReferenceTrajectory t = good;
    c.edit(t);
    const std::string e = error_of([&] { db.write_trajectory("m", "path", t); });
    EXPECT_NE(e.find(c.expect), std::string::npos) << "expected '" << c.expect << "', got '" << e << "'";
    EXPECT_NE(e.find("trajectory 'path'"), std::string::npos) << e;
  }
  EXPECT_TRUE(db.trajectories("m").empty());
  db.write_trajectory("m", "path", good);
  const std::string e = error_of([&] { db.read_trajectory("m", "other"); });
  EXPECT_NE(e.find("no trajectory 'other'"), std::string::npos) << e;
  EXPECT_NE(e.find("path"), std::string::npos) << e;
  // Overwriting a trajectory replaces it entirely.
  db.write_trajectory("m", "path", {good.begin(), good.begin() + 3});
  EXPECT_EQ(db.read_trajectory("m", "path").size(), 3u);
}

TEST(MapDatabase, ReadOnlyRefusesWrites) {
  TempDir dir;
  const auto file = dir / "m.wiln";
  { MapDatabase(file, MapDatabase::Access::ReadWrite).create_map("m", meta()); }
  MapDatabase db(file, MapDatabase::Access::ReadOnly);
  const std::string e = error_of([&] { db.write_cell("m", {}, make_cell(1, {}, 1, 10)); });
  EXPECT_NE(e.find("read-only"), std::string::npos) << e;
  EXPECT_NE(e.find(file.string()), std::string::npos) << e;
  EXPECT_NE(error_of([&] { db.create_map("n", meta()); }).find("read-only"), std::string::npos);
  EXPECT_NE(error_of([&] { db.write_trajectory("m", "p", fixtures::make_trajectory(1, 3)); }).find("read-only"),
            std::string::npos);
}

TEST(MapDatabase, SnapshotIgnoresLaterCommitsOfOtherConnections) {
  TempDir dir;
  const auto file = dir / "m.wiln";
  MapDatabase writer(file, MapDatabase::Access::ReadWrite);
  writer.create_map("m", meta());
  writer.write_cell("m", {0, 0, 0}, make_cell(1, {0, 0, 0}, 1, 100));
  MapDatabase reader(file, MapDatabase::Access::ReadOnly);
  {
    const MapDatabase::ReadSnapshot snap(reader);
    writer.write_cell("m", {1, 0, 0}, make_cell(1, {1, 0, 0}, 1, 100));
    writer.write_cell("m", {0, 0, 0}, make_cell(1, {0, 0, 0}, 2, 50));
    EXPECT_EQ(reader.cell_keys("m").size(), 1u);
    EXPECT_EQ(reader.read_cell("m", {0, 0, 0})->size(), 100);
    const MapDatabase::ReadSnapshot nested(reader);  // shares the outer snapshot
    EXPECT_EQ(reader.info("m").cells, 1);
    EXPECT_NE(error_of([&] { reader.erase_cell("m", {}); }).find("read-only"),
              std::string::npos);
  }
  EXPECT_EQ(reader.cell_keys("m").size(), 2u);
  EXPECT_EQ(reader.read_cell("m", {0, 0, 0})->size(), 50);
  {
    const MapDatabase::ReadSnapshot snap(writer);
    EXPECT_NE(error_of([&] { writer.erase_cell("m", {}); }).find("ReadSnapshot"), std::string::npos);
  }
  writer.erase_cell("m", {});
  EXPECT_EQ(reader.cell_keys("m").size(), 1u);
}

TEST(MapDatabase, FileIsInWalModeWithTheWilnApplicationId) {
  TempDir dir;
  const auto file = dir / "m.wiln";
  { MapDatabase(file, MapDatabase::Access::ReadWrite).create_map("m", meta()); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  auto pragma = [&](const char* sql) {
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(db, sql, -1, &s, nullptr);
    std::string v = sqlite3_step(s) == SQLITE_ROW ? reinterpret_cast<const char*>(sqlite3_column_text(s, 0)) : "";
    sqlite3_finalize(s);
    return v;
  };
  EXPECT_EQ(pragma("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(pragma("PRAGMA application_id"), std::to_string(kApplicationId));
  EXPECT_EQ(pragma("PRAGMA user_version"), std::to_string(kFormatVersion));
  EXPECT_EQ(pragma("SELECT value FROM wiln_format WHERE key = 'format_version'"), std::to_string(kFormatVersion));
  sqlite3_close(db);
}

TEST(MapDatabase, OptionsAreValidated) {
  TempDir dir;
  StoreOptions o;
  o.compression_level = 12;
  EXPECT_NE(error_of([&] { MapDatabase(dir / "m.wiln", MapDatabase::Access::ReadWrite, o); }).find("compression_level"),
            std::string::npos);
  o.compression_level = 1;
  o.synchronous_full = false;
  MapDatabase db(dir / "m.wiln", MapDatabase::Access::ReadWrite, o);
  db.create_map("m", meta());
  const PointCloud c = make_cell(1, {}, 1, 3000);
  db.write_cell("m", {}, c);
  EXPECT_TRUE(bitwise_equal(*db.read_cell("m", {}), c));
}

TEST(MapDatabase, ReadCellsMatchesReadCellAndNamesTheDamagedOne) {
  TempDir dir;
  const auto file = dir / "m.wiln";
  std::vector<CellKey> keys;
  {
    MapDatabase db(file, MapDatabase::Access::ReadWrite);
    db.create_map("m", meta());
    for (int c = 0; c < 12; ++c) {
      keys.push_back({c, -c, 0});
      db.write_cell("m", keys.back(), make_cell(6, keys.back(), 1, 500 + 300 * c));
    }
  }
  keys.insert(keys.begin() + 5, CellKey{99, 99, 99});  // absent
  {
    const MapDatabase db(file, MapDatabase::Access::ReadOnly);
    const auto cells = db.read_cells("m", keys);
    ASSERT_EQ(cells.size(), keys.size());
    for (std::size_t n = 0; n < keys.size(); ++n) {
      const auto one = db.read_cell("m", keys[n]);
      ASSERT_EQ(cells[n].has_value(), one.has_value()) << n;
      if (one) {
        EXPECT_TRUE(bitwise_equal(*cells[n], *one)) << n;
      }
    }
    EXPECT_FALSE(cells[5].has_value());
    EXPECT_NE(error_of([&] { db.read_cells("zzz", keys); }).find("no map named 'zzz'"), std::string::npos);
  }
  fixtures::raw_exec(file, "UPDATE cells SET points = 7 WHERE i = 8;");
  const MapDatabase db(file, MapDatabase::Access::ReadOnly);
  const std::string e = error_of([&] { db.read_cells("m", keys); });
  EXPECT_NE(e.find("map 'm' cell (8,-8,0): point count differs"), std::string::npos) << e;
}

// After a clean close the database file alone holds everything: a user copies maps.wiln to the robot without its
// -wal file. With another connection still open (a viewer, a repeat reading beside a teach), SQLite leaves the
// WAL to that one, and the file alone was empty; closing a writer now checkpoints into the file.
TEST(MapDatabase, AfterACleanCloseTheFileAloneHoldsEveryMap) {
  TempDir dir;
  const auto file = dir / "maps.wiln";
  const auto copy = dir / "copy.wiln";
  for (const bool with_reader : {false, true}) {
    SCOPED_TRACE(with_reader ? "a reader open while the writer closes" : "the writer alone");
    std::filesystem::remove(file);
    std::filesystem::remove(std::filesystem::path(file.string() + "-wal"));
    std::filesystem::remove(copy);
    std::optional<MapDatabase> reader;
    {
      MapDatabase db(file, MapDatabase::Access::ReadWrite);
      db.create_map("A", meta());
      for (int c = 0; c < 20; ++c) db.write_cell("A", CellKey{c, 0, 0}, make_cell(7, CellKey{c, 0, 0}, 1, 3000));
      db.write_trajectory("A", "path", fixtures::make_trajectory(7, 400));
      if (with_reader) reader.emplace(file, MapDatabase::Access::ReadOnly);
    }
    const std::filesystem::path wal(file.string() + "-wal");
    if (!with_reader) {
      EXPECT_FALSE(std::filesystem::exists(wal));  // the last connection closed: no WAL
    }
    std::filesystem::copy_file(file, copy);  // the file alone
    reader.reset();
    const MapDatabase db(copy, MapDatabase::Access::ReadOnly);
    ASSERT_EQ(db.maps().size(), 1u);
    EXPECT_EQ(db.cell_keys("A").size(), 20u);
    EXPECT_EQ(db.read_trajectory("A", "path").size(), 400u);
  }
}

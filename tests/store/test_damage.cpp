// Damage inside a database that SQLite itself considers sound (bytes of a blob flipped, a row edited behind
// wiln's back) is found by check() and by read_cell / read_trajectory, naming the map, the cell and the problem;
// undamaged cells still read.
#include <gtest/gtest.h>

#include <fstream>

#include "store_fixtures.hpp"
#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/store/cell_codec.hpp"
#include "wiln/store/map_database.hpp"

using namespace wiln;
using namespace wiln::store;
using fixtures::TempDir;

namespace {

std::filesystem::path make_db(const TempDir& dir) {
  const auto file = dir / "maps.wiln";
  MapDatabase db(file, MapDatabase::Access::ReadWrite);
  db.create_map("forest", MapMetadata{});
  db.create_map("road", MapMetadata{});
  for (int c = 0; c < 5; ++c) {
    db.write_cell("forest", {c, -1, 0}, fixtures::make_cell(4, {c, -1, 0}, 1, 3000));
    db.write_cell("road", {c, 2, 0}, fixtures::make_cell(4, {c, 2, 0}, 1, 3000));
  }
  db.write_trajectory("forest", "path", fixtures::make_trajectory(4, 200));
  db.write_trajectory("road", "path", fixtures::make_trajectory(5, 200));
  return file;
}

std::string read_error(const MapDatabase& db, const std::string& map, const CellKey& k) {
  try {
    db.read_cell(map, k);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Damage, FlippedBlobBytesAreReportedForThatCellOnly) {
  WILN_SEEDED_RNG();
  TempDir dir;
  const auto file = make_db(dir);
  const CellKey bad{2, -1, 0};
  std::size_t at = 0;
  fixtures::raw_edit_blob(file, "forest", bad, [&](std::vector<std::uint8_t>& b) {
    // A bit inside the compressed payload. About one flip in a thousand leaves inflate's output unchanged
    // (test_cell_codec.cpp): such a flip is no damage, so another bit is taken.
    for (;;) {
      at = kCellHeaderBytes + rng() % (b.size() - kCellHeaderBytes);
      const auto bit = static_cast<std::uint8_t>(1u << (rng() % 8));
      b[at] ^= bit;
      try {
        decode_cell(b);
      } catch (const Error&) {
        break;
      }
      b[at] ^= bit;
    }
  });
  SCOPED_TRACE("flipped byte " + std::to_string(at));
  const MapDatabase db(file, MapDatabase::Access::ReadOnly);
  const CheckReport r = db.check();
  EXPECT_TRUE(r.sqlite_ok) << r.sqlite_message;  // SQLite sees a valid row: only wiln's checks can tell
  EXPECT_FALSE(r.sound());
  EXPECT_EQ(r.cells_checked, 10);
  EXPECT_EQ(r.trajectories_checked, 2);
  ASSERT_EQ(r.damaged_cells.size(), 1u);
  EXPECT_EQ(r.damaged_cells[0].map, "forest");
  EXPECT_EQ(r.damaged_cells[0].key, bad);
  const std::string& p = r.damaged_cells[0].problem;
  EXPECT_TRUE(p.find("checksum mismatch") != std::string::npos || p.find("corrupt") != std::string::npos ||
              p.find("payload") != std::string::npos)
      << p;
  const std::string e = read_error(db, "forest", bad);
  EXPECT_NE(e.find("map 'forest' cell (2,-1,0)"), std::string::npos) << e;
  EXPECT_NE(e.find(file.string()), std::string::npos) << e;
  for (int c = 0; c < 5; ++c) {
    if (c != 2) {
      EXPECT_TRUE(db.read_cell("forest", {c, -1, 0}).has_value());
    }
    EXPECT_TRUE(db.read_cell("road", {c, 2, 0}).has_value());
  }
}

TEST(Damage, RowsEditedBehindWilnsBack) {
  TempDir dir;
  const auto file = make_db(dir);
  fixtures::raw_exec(file,
                     "UPDATE cells SET points = points + 1 WHERE i = 0 AND j = -1;"
                     "UPDATE cells SET bytes = 17 WHERE i = 1 AND j = -1;"
                     "UPDATE cells SET x_max = x_max + 1 WHERE i = 3 AND j = -1;"
                     "UPDATE cells SET blob = substr(blob, 1, 30) WHERE i = 4 AND j = -1;"
                     "UPDATE cells SET blob = zeroblob(100) WHERE i = 0 AND j = 2;"
                     // A key changed consistently in the table and its index: SQLite is content, the loader is not.
                     "UPDATE cells SET i = 40 WHERE i = 2 AND j = -1;");
  // A pose value changed (the checksum of the trajectory catches it) and a pose deleted.
  fixtures::raw_exec(file,
                     "UPDATE trajectory_poses SET x = x + 0.001 WHERE seq = 50 AND trajectory_id = "
                     "(SELECT t.id FROM trajectories t JOIN maps m ON m.id = t.map_id WHERE m.name = 'forest');"
                     "DELETE FROM trajectory_poses WHERE seq = 10 AND trajectory_id = "
                     "(SELECT t.id FROM trajectories t JOIN maps m ON m.id = t.map_id WHERE m.name = 'road');");
  const MapDatabase db(file, MapDatabase::Access::ReadOnly);
  const CheckReport r = db.check();
  EXPECT_TRUE(r.sqlite_ok);
  std::map<std::string, std::string> found;  // "map i" → problem
  for (const auto& d : r.damaged_cells) found[d.map + " " + std::to_string(d.key.i)] = d.problem;
  ASSERT_EQ(found.size(), 6u);
  for (const auto& [cell, expect] : std::vector<std::pair<std::string, std::string>>{
           {"forest 0", "point count differs"},
           {"forest 1", "blob size differs"},
           {"forest 3", "bounding box"},
           {"forest 4", "truncated blob"},
           {"road 0", "bad magic"},
           {"forest 40", "outside the cell its key names"}})
    EXPECT_NE(found[cell].find(expect), std::string::npos) << cell << ": " << found[cell];
  ASSERT_EQ(r.damaged_trajectories.size(), 2u);
  EXPECT_NE(r.damaged_trajectories[0].find("forest/path: checksum mismatch"), std::string::npos)
      << r.damaged_trajectories[0];
  EXPECT_NE(r.damaged_trajectories[1].find("road/path: pose 10 is missing"), std::string::npos)
      << r.damaged_trajectories[1];
  EXPECT_NE(read_error(db, "forest", {0, -1, 0}).find("point count differs"), std::string::npos);
  try {
    db.read_trajectory("forest", "path");
    FAIL() << "a damaged trajectory was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("trajectory 'path' is damaged: checksum mismatch"), std::string::npos)
        << e.what();
  }
}

TEST(Damage, ATrajectoryHeaderThatDisagreesWithItsPosesIsDamaged) {
  // `map info` shows the header's length and segment count: a header edited behind wiln's back (the poses and
  // their checksum intact) must not be reported sound.
  TempDir dir;
  const auto file = make_db(dir);
  {
    const MapDatabase db(file, MapDatabase::Access::ReadOnly);
    ASSERT_TRUE(db.check().sound());
  }
  fixtures::raw_exec(file,
                     "UPDATE trajectories SET length = length * 2 WHERE map_id = (SELECT id FROM maps WHERE name = 'forest');"
                     "UPDATE trajectories SET segments = segments + 1 WHERE map_id = (SELECT id FROM maps WHERE name = 'road');");
  const MapDatabase db(file, MapDatabase::Access::ReadOnly);
  const CheckReport r = db.check();
  EXPECT_FALSE(r.sound());
  ASSERT_EQ(r.damaged_trajectories.size(), 2u);
  EXPECT_NE(r.damaged_trajectories[0].find("forest/path: its header says"), std::string::npos) << r.damaged_trajectories[0];
  EXPECT_NE(r.damaged_trajectories[0].find("m long"), std::string::npos) << r.damaged_trajectories[0];
  EXPECT_NE(r.damaged_trajectories[1].find("road/path: its header says"), std::string::npos) << r.damaged_trajectories[1];
  EXPECT_NE(r.damaged_trajectories[1].find("segments"), std::string::npos) << r.damaged_trajectories[1];
  EXPECT_THROW(db.read_trajectory("road", "path"), Error);
}

TEST(Damage, CorruptSqlitePagesAreReported) {
  // Bytes of the file itself overwritten (a bad sector): SQLite's own integrity check fails, cells on intact
  // pages are still checked one by one.
  TempDir dir;
  const auto file = make_db(dir);
  const auto size = std::filesystem::file_size(file);
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    for (std::uintmax_t off = size / 2; off < size / 2 + 3 * 4096; off += 64) {
      f.seekp(static_cast<std::streamoff>(off));
      f.write("\xde\xad\xbe\xef garbage garbage", 20);
    }
  }
  const MapDatabase db(file, MapDatabase::Access::ReadOnly);
  const CheckReport r = db.check();
  EXPECT_FALSE(r.sound());
  EXPECT_TRUE(!r.sqlite_ok || !r.damaged_cells.empty() || !r.damaged_trajectories.empty());
}

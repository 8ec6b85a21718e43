// Opening refuses, with a message naming the file and the reason, everything that is not a sound wiln map
// database of a format this build reads, and never modifies such a file.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "store_fixtures.hpp"
#include "wiln/core/error.hpp"
#include "wiln/store/map_database.hpp"

using namespace wiln;
using namespace wiln::store;
using fixtures::TempDir;

namespace {

std::string bytes_of(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write_bytes(const std::filesystem::path& p, const std::string& b) { std::ofstream(p, std::ios::binary) << b; }

// Opening `file` with `access` must throw wiln::Error whose message names the file and holds `expect`.
void expect_refused(const std::filesystem::path& file, MapDatabase::Access access, const std::string& expect) {
  try {
    MapDatabase db(file, access);
    ADD_FAILURE() << file << " opened; expected a refusal containing '" << expect << "'";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(expect), std::string::npos) << "message: " << m;
    EXPECT_NE(m.find(file.string()), std::string::npos) << "message does not name the file: " << m;
  }
}

// Refused in both modes, and the file (and any sibling) left exactly as it was.
void expect_refused_untouched(const std::filesystem::path& file, const std::string& expect) {
  const std::string before = bytes_of(file);
  expect_refused(file, MapDatabase::Access::ReadOnly, expect);
  expect_refused(file, MapDatabase::Access::ReadWrite, expect);
  EXPECT_EQ(bytes_of(file), before) << file << " was modified";
  std::filesystem::path wal = file;
  wal += "-wal";
  EXPECT_FALSE(std::filesystem::exists(wal));
}

std::filesystem::path make_db(const TempDir& dir, const std::string& name, int cells = 6) {
  const auto file = dir / name;
  MapDatabase db(file, MapDatabase::Access::ReadWrite);
  MapMetadata m;
  db.create_map("m", m);
  for (int c = 0; c < cells; ++c) db.write_cell("m", {c, 0, 0}, fixtures::make_cell(1, {c, 0, 0}, 1, 8000));
  db.write_trajectory("m", "path", fixtures::make_trajectory(1, 300));
  return file;
}

}  // namespace

TEST(OpenRefusal, MissingEmptyAndDirectory) {
  TempDir dir;
  expect_refused(dir / "none.wiln", MapDatabase::Access::ReadOnly, "no such file");
  EXPECT_FALSE(std::filesystem::exists(dir / "none.wiln"));
  write_bytes(dir / "empty.wiln", "");
  expect_refused(dir / "empty.wiln", MapDatabase::Access::ReadOnly, "empty file");
  { MapDatabase db(dir / "empty.wiln", MapDatabase::Access::ReadWrite); }  // an empty file is initialised
  EXPECT_NO_THROW(MapDatabase(dir / "empty.wiln", MapDatabase::Access::ReadOnly));
  std::filesystem::create_directory(dir / "folder");
  expect_refused(dir / "folder", MapDatabase::Access::ReadWrite, "is a directory");
}

TEST(OpenRefusal, TextAndOtherBinaryFiles) {
  TempDir dir;
  write_bytes(dir / "notes.wiln", "map: forest\ncells: 12\n");
  expect_refused_untouched(dir / "notes.wiln", "a text file, not a wiln map database");
  write_bytes(dir / "image.wiln", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
  expect_refused_untouched(dir / "image.wiln", "not a SQLite database");
  write_bytes(dir / "short.wiln", "SQLite");
  expect_refused_untouched(dir / "short.wiln", "not a wiln map database");
  write_bytes(dir / "zeros.wiln", std::string(8192, '\0'));
  expect_refused_untouched(dir / "zeros.wiln", "not a SQLite database");
}

TEST(OpenRefusal, ForeignSqliteDatabases) {
  TempDir dir;
  const auto other = dir / "other.db";
  fixtures::raw_exec(other, "CREATE TABLE readings(t REAL, value REAL); INSERT INTO readings VALUES (1, 2);");
  expect_refused_untouched(other, "another application");
  expect_refused(other, MapDatabase::Access::ReadOnly, "tables: readings");
  const auto gpkg = dir / "geo.gpkg";
  fixtures::raw_exec(gpkg, "PRAGMA application_id = 1196444487; CREATE TABLE gpkg_contents(table_name TEXT);");
  expect_refused_untouched(gpkg, "application_id 0x47504b47");
  // A valid SQLite file with no tables at all is not a map database either (read-only: nothing to initialise).
  const auto bare = dir / "bare.db";
  fixtures::raw_exec(bare, "CREATE TABLE x(a); DROP TABLE x; VACUUM;");
  ASSERT_GT(std::filesystem::file_size(bare), 0u);
  expect_refused(bare, MapDatabase::Access::ReadOnly, "an empty SQLite database");
  // No table but a view, a trigger-less schema object or a user version: somebody's database, refused byte for
  // byte untouched (not turned into WAL mode or given wiln's tables).
  const auto views = dir / "views.db";
  fixtures::raw_exec(views, "CREATE VIEW answer AS SELECT 42 AS value;");
  expect_refused_untouched(views, "view answer");
  const auto versioned = dir / "versioned.db";
  fixtures::raw_exec(versioned, "PRAGMA user_version = 3; CREATE TABLE x(a); DROP TABLE x;");
  expect_refused_untouched(versioned, "another application");
}

TEST(OpenRefusal, ANameStartingWithFileIsAFileNotAnSqliteUri) {
  // "file:m.wiln?mode=memory" as a URI would be a database in RAM: a teach into it would be lost at exit.
  TempDir dir;
  const auto cwd = std::filesystem::current_path();
  std::filesystem::current_path(dir.path());
  try {
    const std::filesystem::path name = "file:m.wiln?mode=memory";
    {
      MapDatabase db(name, MapDatabase::Access::ReadWrite);
      db.create_map("m", MapMetadata{});
      db.write_cell("m", {0, 0, 0}, fixtures::make_cell(1, {0, 0, 0}, 1, 100));
    }
    EXPECT_TRUE(std::filesystem::exists(dir / "file:m.wiln?mode=memory"));
    const MapDatabase back(name, MapDatabase::Access::ReadOnly);
    EXPECT_EQ(back.info("m").points, 100);
    expect_refused("FILE:none.wiln", MapDatabase::Access::ReadOnly, "no such file");
  } catch (...) {
    std::filesystem::current_path(cwd);
    throw;
  }
  std::filesystem::current_path(cwd);
}

TEST(OpenRefusal, NewerFormatVersionIsRefusedAndNotTouched) {
  TempDir dir;
  for (const std::string sql : {"PRAGMA user_version = 2; UPDATE wiln_format SET value = '2' WHERE key = 'format_version';",
                                "PRAGMA user_version = 7;",
                                "UPDATE wiln_format SET value = '3' WHERE key = 'format_version';"}) {
    const auto file = make_db(dir, "newer.wiln", 1);
    fixtures::raw_exec(file, sql + " PRAGMA wal_checkpoint(TRUNCATE); PRAGMA journal_mode = DELETE;");
    expect_refused_untouched(file, "written by a newer wiln");
    expect_refused(file, MapDatabase::Access::ReadOnly, "this build of wiln reads format version 1");
    std::filesystem::remove(file);
  }
}

TEST(OpenRefusal, InconsistentOrIncompleteSchema) {
  TempDir dir;
  const auto a = make_db(dir, "a.wiln", 1);
  fixtures::raw_exec(a, "PRAGMA user_version = 0;");
  expect_refused(a, MapDatabase::Access::ReadOnly, "format version 0 in the header, '1' in the wiln_format table");
  const auto b = make_db(dir, "b.wiln", 1);
  fixtures::raw_exec(b, "DROP TABLE trajectory_poses;");
  expect_refused(b, MapDatabase::Access::ReadWrite, "table 'trajectory_poses' is missing");
  const auto c = make_db(dir, "c.wiln", 1);
  fixtures::raw_exec(c, "DELETE FROM wiln_format;");
  expect_refused(c, MapDatabase::Access::ReadOnly, "no format_version");
  const auto d = make_db(dir, "d.wiln", 1);
  fixtures::raw_exec(d, "ALTER TABLE cells RENAME COLUMN blob TO data;");
  expect_refused(d, MapDatabase::Access::ReadOnly, "damaged wiln map database schema");
}

TEST(OpenRefusal, TruncatedFiles) {
  TempDir dir;
  const auto good = make_db(dir, "good.wiln");
  const std::string bytes = bytes_of(good);
  ASSERT_GT(bytes.size(), 100000u);
  const std::size_t page = 4096;
  struct Case {
    std::size_t size;
    const char* expect;
  };
  for (const Case c : {Case{50, "shorter than the 100-byte SQLite header"}, Case{bytes.size() / 2, "truncated"},
                       Case{bytes.size() - 1, "truncated"}, Case{bytes.size() - page, "the SQLite header says"},
                       Case{page, "the SQLite header says"}}) {
    const auto cut = dir / ("cut_" + std::to_string(c.size) + ".wiln");
    write_bytes(cut, bytes.substr(0, c.size));
    expect_refused_untouched(cut, c.expect);
  }
  // The intact copy opens and is sound.
  const auto copy = dir / "copy.wiln";
  write_bytes(copy, bytes);
  EXPECT_TRUE(MapDatabase(copy, MapDatabase::Access::ReadOnly).check().sound());
}

TEST(OpenRefusal, DamagedSqliteHeader) {
  TempDir dir;
  const auto file = make_db(dir, "h.wiln", 1);
  std::string b = bytes_of(file);
  b[15] = 'x';
  write_bytes(file, b);
  expect_refused_untouched(file, "damaged SQLite header");
  b = bytes_of(make_db(dir, "p.wiln", 1));
  b[16] = 0;
  b[17] = 3;  // page size 3
  write_bytes(dir / "p.wiln", b);
  expect_refused_untouched(dir / "p.wiln", "page size 3");
}

#include "wiln/store/map_database.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <set>
#include <sstream>

#include "wiln/core/error.hpp"
#include "wiln/store/cell_codec.hpp"
#include "wiln/store/sqlite_util.hpp"

namespace wiln::store {

using detail::Query;
using detail::ReadScope;

namespace {
// Every row `s` gives for the map whose id is bound as its first parameter, each turned into a T by `row`.
// Columns 0–2 of a cell row: its (i, j, k).
CellKey cell_key(Query& q) {
  return {static_cast<std::int32_t>(q.i64(0)), static_cast<std::int32_t>(q.i64(1)), static_cast<std::int32_t>(q.i64(2))};
}

template <class T, class Row>
std::vector<T> rows_of_map(const detail::Statement& s, const std::string& file, std::int64_t map_id, const std::string& doing,
                           Row row) {
  Query q(s, file, doing);
  q.bind(1, map_id);
  std::vector<T> out;
  while (q.step()) out.push_back(row(q));
  return out;
}
}  // namespace
using detail::Statement;
using detail::WriteTransaction;

namespace {

constexpr const char* kCreatedBy = "wiln 0.1.0";

// Format version 1. STRICT tables (SQLite ≥ 3.37) so that a value of the wrong type is refused at write time.
// Pose values are declared ANY, not REAL: a REAL column stores an integral double as an integer and reads
// back +0.0 for −0.0 (rotation entries such as −sin 0), which would break the bit-exact round trip.
constexpr const char* kSchema = R"sql(
CREATE TABLE wiln_format(
  key TEXT PRIMARY KEY NOT NULL,
  value TEXT NOT NULL) STRICT, WITHOUT ROWID;
CREATE TABLE maps(
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  cell_size REAL NOT NULL CHECK (cell_size > 0),
  sensor TEXT NOT NULL,
  config_yaml TEXT NOT NULL,
  created_utc TEXT NOT NULL) STRICT;
CREATE TABLE map_metadata(
  map_id INTEGER NOT NULL REFERENCES maps(id) ON DELETE CASCADE,
  key TEXT NOT NULL,
  value TEXT NOT NULL,
  PRIMARY KEY (map_id, key)) STRICT, WITHOUT ROWID;
CREATE TABLE cells(
  map_id INTEGER NOT NULL REFERENCES maps(id) ON DELETE CASCADE,
  i INTEGER NOT NULL,
  j INTEGER NOT NULL,
  k INTEGER NOT NULL,
  points INTEGER NOT NULL CHECK (points > 0),
  bytes INTEGER NOT NULL,
  x_min REAL NOT NULL, y_min REAL NOT NULL, z_min REAL NOT NULL,
  x_max REAL NOT NULL, y_max REAL NOT NULL, z_max REAL NOT NULL,
  blob BLOB NOT NULL,
  PRIMARY KEY (map_id, i, j, k)) STRICT;
CREATE TABLE trajectories(
  id INTEGER PRIMARY KEY,
  map_id INTEGER NOT NULL REFERENCES maps(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  poses INTEGER NOT NULL,
  length REAL NOT NULL,
  segments INTEGER NOT NULL,
  crc32 INTEGER NOT NULL,
  created_utc TEXT NOT NULL,
  UNIQUE (map_id, name)) STRICT;
CREATE TABLE trajectory_poses(
  trajectory_id INTEGER NOT NULL REFERENCES trajectories(id) ON DELETE CASCADE,
  seq INTEGER NOT NULL,
  t ANY NOT NULL,
  x ANY NOT NULL, y ANY NOT NULL, z ANY NOT NULL,
  r00 ANY NOT NULL, r01 ANY NOT NULL, r02 ANY NOT NULL,
  r10 ANY NOT NULL, r11 ANY NOT NULL, r12 ANY NOT NULL,
  r20 ANY NOT NULL, r21 ANY NOT NULL, r22 ANY NOT NULL,
  segment INTEGER NOT NULL,
  direction INTEGER NOT NULL CHECK (direction IN (-1, 1)),
  PRIMARY KEY (trajectory_id, seq)) STRICT, WITHOUT ROWID;
)sql";

const std::vector<std::string> kTables{"cells",        "map_metadata",     "maps",
                                       "trajectories", "trajectory_poses", "wiln_format"};

std::string now_utc() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string key_text(const CellKey& k) {
  return "(" + std::to_string(k.i) + "," + std::to_string(k.j) + "," + std::to_string(k.k) + ")";
}

void check_name(const std::string& what, const std::string& name) {
  if (name.empty()) throw Error(what + " name is empty");
  const std::string_view suffix = MapDatabase::kStagingSuffix;
  const bool staging = what == "map" && name.size() > suffix.size() && name.ends_with(suffix);
  if (name.size() - (staging ? suffix.size() : 0) > 256)
    throw Error(what + " name '" + name.substr(0, 40) + "…' is longer than 256 bytes");
  for (const char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      throw Error(what + " name '" + name + "' contains a control character");
  if (name.front() == ' ' || name.back() == ' ') throw Error(what + " name '" + name + "' starts or ends with a space");
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// What the SQLite header tells before SQLite opens the file: a text file, a truncated file or another
// format is refused here with a precise message (SQLite itself says only "file is not a database", and
// notices truncation only when it reaches a missing page).
void inspect_file(const std::filesystem::path& file, const std::string& name, bool read_only, bool& is_empty) {
  std::error_code ec;
  const auto st = std::filesystem::status(file, ec);
  is_empty = false;
  if (!std::filesystem::exists(st)) {
    if (read_only) throw FileError::whole(name, "no such file");
    is_empty = true;
    return;
  }
  if (std::filesystem::is_directory(st)) throw FileError::whole(name, "is a directory, not a map database");
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (ec) throw FileError::whole(name, "cannot read the file size (" + ec.message() + ")");
  if (size == 0) {
    if (read_only) throw FileError::whole(name, "empty file (0 bytes), not a wiln map database");
    is_empty = true;
    return;
  }
  std::array<unsigned char, 100> h{};
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileError::whole(name, "cannot open for reading");
  in.read(reinterpret_cast<char*>(h.data()), h.size());
  const auto got = static_cast<std::size_t>(in.gcount());
  static constexpr char kMagic[16] = "SQLite format 3";  // with its terminating NUL: 16 bytes
  if (got < 16 || std::memcmp(h.data(), kMagic, 16) != 0) {
    bool text = true;
    for (std::size_t b = 0; b < got; ++b)
      if (h[b] < 0x09 || (h[b] > 0x0d && h[b] < 0x20 && h[b] != 0x1b)) text = false;
    if (got >= 16 && std::memcmp(h.data(), kMagic, 15) == 0)
      throw FileError::whole(name, "damaged SQLite header, not a readable wiln map database");
    throw FileError::whole(name, text ? "a text file, not a wiln map database (no SQLite header)"
                                      : "not a SQLite database, so not a wiln map database (unknown binary content)");
  }
  if (got < 100)
    throw FileError::whole(name, "truncated: " + std::to_string(size) + " bytes, shorter than the 100-byte SQLite header");
  auto be32 = [&](int o) {
    return (std::uint32_t{h[o]} << 24) | (std::uint32_t{h[o + 1]} << 16) | (std::uint32_t{h[o + 2]} << 8) | h[o + 3];
  };
  std::uint32_t page = (std::uint32_t{h[16]} << 8) | h[17];
  if (page == 1) page = 65536;
  if (page < 512 || page > 65536 || (page & (page - 1)) != 0)
    throw FileError::whole(name, "damaged SQLite header (page size " + std::to_string(page) + ")");
  // A write-ahead log with content may hold pages the main file does not have yet (after a kill), so the size
  // checks apply only when the log is absent or empty.
  std::filesystem::path wal = file;
  wal += "-wal";
  const bool wal_has_data = std::filesystem::exists(wal, ec) && std::filesystem::file_size(wal, ec) > 0 && !ec;
  if (wal_has_data) return;
  const std::uint32_t pages = be32(28), change = be32(24), valid_for = be32(92);
  // The in-header page count is valid when the change counter matches "version-valid-for" (SQLite ≥ 3.7.0).
  if (pages != 0 && change == valid_for && size < std::uintmax_t{pages} * page)
    throw FileError::whole(name, "truncated: the SQLite header says " + std::to_string(pages) + " pages of " +
                                     std::to_string(page) + " bytes (" + std::to_string(std::uintmax_t{pages} * page) +
                                     " bytes), the file has " + std::to_string(size));
  if (size % page != 0)
    throw FileError::whole(name, "truncated: " + std::to_string(size) + " bytes is not a whole number of " +
                                     std::to_string(page) + "-byte pages");
}

// Trajectory pose values in storage order, and their checksum (little-endian bytes of every value).
std::array<double, 13> pose_values(const ReferencePose& p) {
  const Eigen::Matrix3d R = p.pose.linear();
  const Eigen::Vector3d t = p.pose.translation();
  return {p.t, t.x(), t.y(), t.z(), R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)};
}

std::uint32_t trajectory_crc(const ReferenceTrajectory& traj) {
  std::vector<std::uint8_t> bytes;
  bytes.reserve(traj.size() * 112);
  auto put = [&](std::uint64_t v, int n) {
    for (int b = 0; b < n; ++b) bytes.push_back(static_cast<std::uint8_t>(v >> (8 * b)));
  };
  for (const auto& p : traj) {
    for (const double v : pose_values(p)) put(std::bit_cast<std::uint64_t>(v), 8);
    put(static_cast<std::uint32_t>(p.segment), 4);
    put(static_cast<std::uint32_t>(p.direction), 4);
  }
  return crc32(bytes);
}

// Returns the problem with a trajectory, or "" (shared by write_trajectory, read_trajectory and check).
std::string trajectory_problem(const ReferenceTrajectory& traj) {
  if (traj.empty()) return "it has no poses";
  for (std::size_t n = 0; n < traj.size(); ++n) {
    const ReferencePose& p = traj[n];
    const std::string at = "pose " + std::to_string(n) + ": ";
    for (const double v : pose_values(p))
      if (!std::isfinite(v)) return at + "non-finite value";
    const Eigen::Matrix4d& M = p.pose.matrix();
    if (M(3, 0) != 0 || M(3, 1) != 0 || M(3, 2) != 0 || M(3, 3) != 1) return at + "last matrix row is not 0 0 0 1";
    const Eigen::Matrix3d R = p.pose.linear();
    const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (ortho > 1e-6 || R.determinant() < 0)
      return at + "rotation is not orthonormal (|RᵀR − I| = " + std::to_string(ortho) + ")";
    if (p.direction != 1 && p.direction != -1) return at + "direction " + std::to_string(p.direction) + " is not ±1";
    if (p.segment < 0) return at + "negative segment " + std::to_string(p.segment);
    if (n > 0) {
      if (p.t < traj[n - 1].t)
        return at + "time " + std::to_string(p.t) + " s is before the previous pose's " + std::to_string(traj[n - 1].t) + " s";
      if (p.segment < traj[n - 1].segment) return at + "segment decreases";
    }
  }
  return "";
}

TrajectoryInfo summarize(const std::string& name, const ReferenceTrajectory& traj) {
  TrajectoryInfo info;
  info.name = name;
  info.poses = static_cast<std::int64_t>(traj.size());
  std::set<std::int32_t> segments;
  for (std::size_t n = 0; n < traj.size(); ++n) {
    if (n > 0) info.length += (traj[n].pose.translation() - traj[n - 1].pose.translation()).norm();
    segments.insert(traj[n].segment);
  }
  info.segments = static_cast<std::int32_t>(segments.size());
  if (!traj.empty()) {
    info.t_start = traj.front().t;
    info.t_end = traj.back().t;
  }
  return info;
}

}  // namespace

struct MapDatabase::Statements {
  Statement map_id, map_names;
  Statement cell_upsert, cell_delete, cell_select, cell_keys, cell_points, cell_entries;
  Statement traj_ids, traj_names, traj_insert, traj_delete_poses, traj_delete, traj_select, pose_insert, pose_select;
  Statement traj_infos;
};

// ——— opening ————————————————————————————————————————————————————————————————————————————————————————————

MapDatabase::MapDatabase(const std::filesystem::path& file, Access access)
    : MapDatabase(file, access, StoreOptions{}) {}

MapDatabase::MapDatabase(const std::filesystem::path& file, Access access, const StoreOptions& options)
    : file_(file), name_(file.string()), access_(access), options_(options) {
  if (options_.compression_level < 0 || options_.compression_level > 9)
    throw Error("store.compression_level " + std::to_string(options_.compression_level) + " is outside 0..9");
  if (!(options_.busy_timeout >= 0 && options_.busy_timeout <= 3600))
    throw Error("store.busy_timeout must be within 0..3600 s");
  try {
    open();
  } catch (...) {
    st_.reset();
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw;
  }
}

MapDatabase::~MapDatabase() {
  st_.reset();  // statements first: a connection with live statements does not close
  // Everything committed into the database file itself: the last connection's close does that and deletes the
  // WAL, but a reader still open (a viewer, a repeat running beside a teach) leaves it to that reader, which may
  // never write, and the file alone (copied to a robot, opened read-only elsewhere) was then empty. PASSIVE never
  // waits for readers; it copies what no reader still needs, which with idle readers is everything.
  if (db_ && access_ == Access::ReadWrite) sqlite3_wal_checkpoint_v2(db_, nullptr, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr);
  if (db_) sqlite3_close_v2(db_);
}

void MapDatabase::open() {
  const bool read_only = access_ == Access::ReadOnly;
  bool is_new = false;
  inspect_file(file_, name_, read_only, is_new);
  const int flags = read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  // Debian's SQLite reads names starting with "file:" as URIs ("file:m.wiln?mode=memory" would be a database in
  // RAM, lost at exit, and none of the checks above would have looked at it): such a name is a file in the
  // current folder, as for every other program.
  std::string path = file_.string();
  if (path.size() >= 5 && std::equal(path.begin(), path.begin() + 5, "file:", [](char a, char b) {
        return std::tolower(static_cast<unsigned char>(a)) == b;
      }))
    path = "./" + path;
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) detail::throw_sqlite(db_, rc, name_, "opening");
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, static_cast<int>(options_.busy_timeout * 1000.0));
  identify_and_prepare();
}

void MapDatabase::identify_and_prepare() {
  // `tables` names the tables (for messages); `blank` is a database with nothing in it at all — no schema object
  // of any kind (a views-only or triggers-only file is somebody's), no application id, no user version — the only
  // kind wiln may turn into a map database (nothing, not even a PRAGMA, is written to any other).
  bool blank = false;
  auto read_identity = [&](std::int64_t& app_id, std::vector<std::string>& tables) {
    Statement a(db_, "PRAGMA application_id", name_);
    Query qa(a, name_, "reading the application id");
    app_id = qa.step() ? qa.i64(0) : 0;
    Statement v(db_, "PRAGMA user_version", name_);
    Query qv(v, name_, "reading the user version");
    const std::int64_t user_version = qv.step() ? qv.i64(0) : 0;
    Statement t(db_, "SELECT type, name FROM sqlite_schema ORDER BY type <> 'table', name", name_);
    Query qt(t, name_, "listing the tables");
    tables.clear();
    std::size_t objects = 0;
    while (qt.step()) {
      ++objects;
      const std::string type = qt.text(0);
      if (type == "table") tables.push_back(qt.text(1));
      else if ((type == "view" || type == "trigger") && tables.size() < 8) tables.push_back(type + " " + qt.text(1));
    }
    blank = app_id == 0 && user_version == 0 && objects == 0;
  };
  std::int64_t app_id = 0;
  std::vector<std::string> tables;
  read_identity(app_id, tables);
  if (blank) {
    if (access_ == Access::ReadOnly)
      throw FileError::whole(name_, "an empty SQLite database, not a wiln map database");
    initialize_schema();
    read_identity(app_id, tables);
  }
  if (app_id != kApplicationId) {
    std::ostringstream id;
    id << "0x" << std::hex << app_id;
    throw FileError::whole(name_, "a SQLite database of another application (application_id " + id.str() + ", tables: " +
                                      (tables.empty() ? std::string("none") : join(tables)) +
                                      "), not a wiln map database");
  }
  verify_format();
  for (const auto& t : kTables)
    if (std::find(tables.begin(), tables.end(), t) == tables.end())
      throw FileError::whole(name_, "damaged wiln map database: table '" + t + "' is missing");

  if (access_ == Access::ReadWrite) {
    // WAL: readers keep reading while one writer commits, and a killed writer leaves the file consistent.
    Statement jm(db_, "PRAGMA journal_mode = WAL", name_);
    Query q(jm, name_, "enabling the write-ahead log");
    if (!q.step() || q.text(0) != "wal")
      throw FileError::whole(name_, "cannot switch to WAL journal mode (another connection uses another mode?)");
  }
  detail::exec(db_, options_.synchronous_full ? "PRAGMA synchronous = FULL" : "PRAGMA synchronous = NORMAL", name_,
               "setting synchronous");
  detail::exec(db_, "PRAGMA foreign_keys = ON", name_, "enabling foreign keys");

  try {
    st_ = std::make_unique<Statements>();
    auto& s = *st_;
    auto prep = [&](Statement& st, const char* sql) { st = Statement(db_, sql, name_); };
    prep(s.map_id, "SELECT id FROM maps WHERE name = ?1");
    prep(s.map_names, "SELECT name FROM maps ORDER BY name");
    prep(s.cell_upsert,
         "INSERT INTO cells(map_id, i, j, k, points, bytes, x_min, y_min, z_min, x_max, y_max, z_max, blob) "
         "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13) ON CONFLICT (map_id, i, j, k) DO UPDATE SET "
         "points = excluded.points, bytes = excluded.bytes, x_min = excluded.x_min, y_min = excluded.y_min, "
         "z_min = excluded.z_min, x_max = excluded.x_max, y_max = excluded.y_max, z_max = excluded.z_max, "
         "blob = excluded.blob");
    prep(s.cell_delete, "DELETE FROM cells WHERE map_id = ?1 AND i = ?2 AND j = ?3 AND k = ?4");
    prep(s.cell_select,
         "SELECT m.id, c.points, c.bytes, c.blob FROM maps m LEFT JOIN cells c ON c.map_id = m.id AND c.i = ?2 AND "
         "c.j = ?3 AND c.k = ?4 WHERE m.name = ?1");
    prep(s.cell_keys, "SELECT i, j, k FROM cells WHERE map_id = ?1 ORDER BY i, j, k");
    prep(s.cell_points,
         "SELECT m.id, c.points FROM maps m LEFT JOIN cells c ON c.map_id = m.id AND c.i = ?2 AND c.j = ?3 AND "
         "c.k = ?4 WHERE m.name = ?1");
    prep(s.cell_entries,
         "SELECT i, j, k, points, bytes, x_min, y_min, z_min, x_max, y_max, z_max FROM cells WHERE map_id = ?1 "
         "ORDER BY i, j, k");
    prep(s.traj_ids, "SELECT id FROM trajectories WHERE map_id = ?1 AND name = ?2");
    prep(s.traj_names, "SELECT name FROM trajectories WHERE map_id = ?1 ORDER BY name");
    prep(s.traj_insert,
         "INSERT INTO trajectories(map_id, name, poses, length, segments, crc32, created_utc) "
         "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
    prep(s.traj_delete_poses, "DELETE FROM trajectory_poses WHERE trajectory_id = ?1");
    prep(s.traj_delete, "DELETE FROM trajectories WHERE id = ?1");
    prep(s.traj_select, "SELECT id, poses, crc32, length, segments FROM trajectories WHERE map_id = ?1 AND name = ?2");
    prep(s.pose_insert,
         "INSERT INTO trajectory_poses(trajectory_id, seq, t, x, y, z, r00, r01, r02, r10, r11, r12, r20, r21, r22, "
         "segment, direction) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17)");
    prep(s.pose_select,
         "SELECT seq, t, x, y, z, r00, r01, r02, r10, r11, r12, r20, r21, r22, segment, direction "
         "FROM trajectory_poses WHERE trajectory_id = ?1 ORDER BY seq");
    prep(s.traj_infos,
         "SELECT name, poses, length, segments, created_utc, "
         "(SELECT t FROM trajectory_poses WHERE trajectory_id = id ORDER BY seq ASC LIMIT 1), "
         "(SELECT t FROM trajectory_poses WHERE trajectory_id = id ORDER BY seq DESC LIMIT 1) "
         "FROM trajectories WHERE map_id = ?1 ORDER BY name");
  } catch (const Error& e) {
    throw FileError::whole(name_, std::string("damaged wiln map database schema (") + e.what() + ")");
  }
}

void MapDatabase::initialize_schema() {
  // auto_vacuum must be chosen before the first table; INCREMENTAL lets remove_map give space back.
  detail::exec(db_, "PRAGMA auto_vacuum = INCREMENTAL", name_, "creating the database");
  {
    Statement jm(db_, "PRAGMA journal_mode = WAL", name_);
    Query q(jm, name_, "enabling the write-ahead log");
    q.run();
  }
  WriteTransaction tx(db_, name_, "creating the database");
  // Another process may have created it between our check and the write lock.
  {
    Statement t(db_, "SELECT count(*) FROM sqlite_schema", name_);
    Query q(t, name_, "creating the database");
    if (q.step() && q.i64(0) > 0) return;  // rolled back; the caller re-reads the identity
  }
  detail::exec(db_, kSchema, name_, "creating the tables");
  const std::string pragmas = "PRAGMA application_id = " + std::to_string(kApplicationId) +
                              "; PRAGMA user_version = " + std::to_string(kFormatVersion) + ";";
  detail::exec(db_, pragmas.c_str(), name_, "writing the format version");
  Statement ins(db_, "INSERT INTO wiln_format(key, value) VALUES (?1, ?2)", name_);
  for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
           {"format_version", std::to_string(kFormatVersion)}, {"created_utc", now_utc()}, {"created_by", kCreatedBy}}) {
    Query q(ins, name_, "writing the format table");
    q.bind(1, std::string_view(k)).bind(2, std::string_view(v)).run();
  }
  tx.commit();
}

void MapDatabase::verify_format() {
  std::int64_t user_version = 0;
  {
    Statement s(db_, "PRAGMA user_version", name_);
    Query q(s, name_, "reading the format version");
    if (q.step()) user_version = q.i64(0);
  }
  const std::string upgrade = "; this build of wiln reads format version " + std::to_string(kFormatVersion) +
                              ": open it with a newer wiln";
  if (user_version > kFormatVersion)
    throw FileError::whole(name_, "written by a newer wiln (map database format version " + std::to_string(user_version) +
                                      ")" + upgrade);
  std::string table_version;
  try {
    Statement s(db_, "SELECT value FROM wiln_format WHERE key = 'format_version'", name_);
    Query q(s, name_, "reading the format table");
    if (q.step()) table_version = q.text(0);
  } catch (const Error&) {
    throw FileError::whole(name_, "damaged wiln map database: the wiln_format table is missing or unreadable");
  }
  if (table_version.empty())
    throw FileError::whole(name_, "damaged wiln map database: no format_version in the wiln_format table");
  const long long tv = std::strtoll(table_version.c_str(), nullptr, 10);
  if (tv > kFormatVersion)
    throw FileError::whole(name_, "written by a newer wiln (map database format version " + table_version + ")" + upgrade);
  if (user_version < 1 || tv != user_version)
    throw FileError::whole(name_, "damaged wiln map database: format version " + std::to_string(user_version) +
                                      " in the header, '" + table_version + "' in the wiln_format table");
}

FileInfo MapDatabase::file_info() const {
  ReadScope rs(db_, name_);
  FileInfo fi;
  Statement s(db_, "SELECT key, value FROM wiln_format", name_);
  Query q(s, name_, "reading the format table");
  while (q.step()) {
    const std::string k = q.text(0), v = q.text(1);
    if (k == "format_version") fi.format_version = std::atoi(v.c_str());
    else if (k == "created_utc") fi.created_utc = v;
    else if (k == "created_by") fi.created_by = v;
  }
  return fi;
}

// ——— helpers ——————————————————————————————————————————————————————————————————————————————————————————————

void MapDatabase::require_writable(const std::string& doing) const {
  if (access_ == Access::ReadOnly) throw FileError::whole(name_, "opened read-only; cannot " + doing);
  if (!sqlite3_get_autocommit(db_))
    throw Error(name_ + ": cannot " + doing + " while a ReadSnapshot is open on the same connection");
}

void MapDatabase::unknown_map(const std::string& map) const {
  std::vector<std::string> names;
  {
    Query q(st_->map_names, name_, "listing the maps");
    while (q.step()) names.push_back(q.text(0));
  }
  throw Error(name_ + ": no map named '" + map + "' (" +
              (names.empty() ? std::string("the file holds no maps") : "maps: " + join(names)) + ")");
}

std::int64_t MapDatabase::map_id(const std::string& map) const {
  {
    Query q(st_->map_id, name_, "looking up map '" + map + "'");
    q.bind(1, std::string_view(map));
    if (q.step()) return q.i64(0);
  }
  unknown_map(map);
}

std::optional<std::int64_t> MapDatabase::find_map_id(const std::string& map) const {
  Query q(st_->map_id, name_, "looking up map '" + map + "'");
  q.bind(1, std::string_view(map));
  if (q.step()) return q.i64(0);
  return std::nullopt;
}

std::string MapDatabase::where(const std::string& map, const CellKey& key) const {
  return name_ + ": map '" + map + "' cell " + key_text(key);
}

// ——— maps —————————————————————————————————————————————————————————————————————————————————————————————————

void MapDatabase::create_map(const std::string& name, const MapMetadata& metadata, bool replace) {
  check_name("map", name);
  if (!(std::isfinite(metadata.cell_size) && metadata.cell_size > 0))
    throw Error("map '" + name + "': cell_size must be a positive number of metres");
  for (const auto& [k, v] : metadata.extra) {
    (void)v;
    check_name("metadata key", k);
  }
  require_writable("create map '" + name + "'");
  bool removed = false;
  {
    WriteTransaction tx(db_, name_, "creating map '" + name + "'");
    std::optional<std::int64_t> old;
    {
      Query q(st_->map_id, name_, "creating map '" + name + "'");
      q.bind(1, std::string_view(name));
      if (q.step()) old = q.i64(0);
    }
    if (old && !replace)
      throw Error(name_ + ": a map named '" + name + "' exists already (replace it explicitly, or choose another name)");
    if (old) {
      delete_map_rows(*old, "replacing map '" + name + "'");
      removed = true;
    }
    // A map's id is never reused, not even after its map was removed (SQLite would hand out the largest id again):
    // a reader that pinned a map by id (DatabaseCellStorage) then notices that the map it opened was replaced.
    std::int64_t id = 1;
    {
      Statement next(db_,
                     "SELECT max(coalesce((SELECT max(id) FROM maps), 0), "
                     "coalesce((SELECT CAST(value AS INTEGER) FROM wiln_format WHERE key = 'last_map_id'), 0)) + 1",
                     name_);
      Query q(next, name_, "creating map '" + name + "'");
      if (q.step()) id = q.i64(0);
    }
    Statement ins(db_,
                  "INSERT INTO maps(id, name, cell_size, sensor, config_yaml, created_utc) VALUES (?6, ?1, ?2, ?3, ?4, ?5)",
                  name_);
    {
      Query q(ins, name_, "creating map '" + name + "'");
      q.bind(1, std::string_view(name)).bind(2, metadata.cell_size).bind(3, std::string_view(metadata.sensor));
      q.bind(4, std::string_view(metadata.config_yaml)).bind(5, std::string_view(now_utc())).bind(6, id).run();
    }
    {
      Statement last(db_,
                     "INSERT INTO wiln_format(key, value) VALUES ('last_map_id', ?1) "
                     "ON CONFLICT (key) DO UPDATE SET value = excluded.value",
                     name_);
      Query q(last, name_, "creating map '" + name + "'");
      q.bind(1, std::string_view(std::to_string(id))).run();
    }
    Statement meta(db_, "INSERT INTO map_metadata(map_id, key, value) VALUES (?1, ?2, ?3)", name_);
    for (const auto& [k, v] : metadata.extra) {
      Query q(meta, name_, "writing the metadata of map '" + name + "'");
      q.bind(1, id).bind(2, std::string_view(k)).bind(3, std::string_view(v)).run();
    }
    tx.commit();
  }
  if (removed) return_free_pages();
}

bool MapDatabase::has_map(const std::string& name) const {
  Query q(st_->map_id, name_, "looking up map '" + name + "'");
  q.bind(1, std::string_view(name));
  return q.step();
}

MapInfo MapDatabase::info(const std::string& name) const {
  ReadScope rs(db_, name_);
  MapInfo mi;
  mi.name = name;
  Statement s(db_, "SELECT id, cell_size, sensor, config_yaml, created_utc FROM maps WHERE name = ?1", name_);
  std::int64_t id = 0;
  {
    Query q(s, name_, "reading map '" + name + "'");
    q.bind(1, std::string_view(name));
    if (!q.step()) unknown_map(name);
    id = q.i64(0);
    mi.metadata.cell_size = q.real(1);
    mi.metadata.sensor = q.text(2);
    mi.metadata.config_yaml = q.text(3);
    mi.created_utc = q.text(4);
  }
  {
    Statement a(db_, "SELECT count(*), total(points), total(bytes) FROM cells WHERE map_id = ?1", name_);
    Query q(a, name_, "counting the cells of map '" + name + "'");
    q.bind(1, id);
    if (q.step()) {
      mi.cells = q.i64(0);
      mi.points = static_cast<std::int64_t>(q.real(1));
      mi.bytes = static_cast<std::int64_t>(q.real(2));
    }
  }
  {
    Statement m(db_, "SELECT key, value FROM map_metadata WHERE map_id = ?1 ORDER BY key", name_);
    Query q(m, name_, "reading the metadata of map '" + name + "'");
    q.bind(1, id);
    while (q.step()) mi.metadata.extra[q.text(0)] = q.text(1);
  }
  {
    Query q(st_->traj_names, name_, "listing the trajectories of map '" + name + "'");
    q.bind(1, id);
    while (q.step()) mi.trajectories.push_back(q.text(0));
  }
  return mi;
}

std::vector<MapInfo> MapDatabase::maps() const {
  ReadScope rs(db_, name_);
  std::vector<std::string> names;
  {
    Query q(st_->map_names, name_, "listing the maps");
    while (q.step()) names.push_back(q.text(0));
  }
  std::vector<MapInfo> out;
  for (const auto& n : names) out.push_back(info(n));
  return out;
}

void MapDatabase::remove_map(const std::string& name) {
  require_writable("remove map '" + name + "'");
  {
    WriteTransaction tx(db_, name_, "removing map '" + name + "'");
    delete_map_rows(map_id(name), "removing map '" + name + "'");
    tx.commit();
  }
  return_free_pages();
}

void MapDatabase::rename_map(const std::string& from, const std::string& to, bool replace) {
  check_name("map", to);
  require_writable("rename map '" + from + "'");
  bool removed = false;
  {
    WriteTransaction tx(db_, name_, "renaming map '" + from + "' to '" + to + "'");
    const std::int64_t id = map_id(from);  // throws for an unknown map, listing the known ones
    std::optional<std::int64_t> old;
    {
      Query q(st_->map_id, name_, "renaming map '" + from + "'");
      q.bind(1, std::string_view(to));
      if (q.step()) old = q.i64(0);
    }
    if (old && *old == id) return;  // the same map: nothing to do (the transaction rolls back, unchanged)
    if (old && !replace)
      throw Error(name_ + ": cannot rename map '" + from + "' to '" + to + "': a map of that name exists already");
    if (old) {
      delete_map_rows(*old, "replacing map '" + to + "'");
      removed = true;
    }
    Statement up(db_, "UPDATE maps SET name = ?1 WHERE id = ?2", name_);
    Query q(up, name_, "renaming map '" + from + "'");
    q.bind(1, std::string_view(to)).bind(2, id).run();
    tx.commit();
  }
  if (removed) return_free_pages();
}

void MapDatabase::delete_map_rows(std::int64_t map, const std::string& what) {
  const std::string id = std::to_string(map);  // an integer: no SQL built from text
  const std::string sql =
      "DELETE FROM trajectory_poses WHERE trajectory_id IN (SELECT id FROM trajectories WHERE map_id = " + id +
      "); DELETE FROM trajectories WHERE map_id = " + id + "; DELETE FROM cells WHERE map_id = " + id +
      "; DELETE FROM map_metadata WHERE map_id = " + id + "; DELETE FROM maps WHERE id = " + id + ";";
  detail::exec(db_, sql.c_str(), name_, what);
}

void MapDatabase::return_free_pages() {
  // After the commit: the operation has succeeded, whatever happens here. A vacuum that cannot run now (another
  // writer, a full disk) leaves the pages free inside the file, reused by the next writes.
  try {
    detail::exec(db_, "PRAGMA incremental_vacuum", name_, "returning free pages");
  } catch (const Error&) {
  }
}

void MapDatabase::set_metadata(const std::string& map, const std::string& key, const std::string& value) {
  check_name("metadata key", key);
  if (key == "cell_size")
    throw Error(name_ + ": map '" + map + "': cell_size is fixed when the map is created (every cell key depends on it)");
  require_writable("write metadata of map '" + map + "'");
  WriteTransaction tx(db_, name_, "writing metadata of map '" + map + "'");
  const std::int64_t id = map_id(map);
  // sensor and config_yaml are columns of the map; other keys are free pairs.
  if (key == "sensor" || key == "config_yaml") {
    Statement u(db_, key == "sensor" ? "UPDATE maps SET sensor = ?2 WHERE id = ?1" : "UPDATE maps SET config_yaml = ?2 WHERE id = ?1",
                name_);
    Query q(u, name_, "writing metadata of map '" + map + "'");
    q.bind(1, id).bind(2, std::string_view(value)).run();
  } else {
    Statement u(db_,
                "INSERT INTO map_metadata(map_id, key, value) VALUES (?1, ?2, ?3) "
                "ON CONFLICT (map_id, key) DO UPDATE SET value = excluded.value",
                name_);
    Query q(u, name_, "writing metadata of map '" + map + "'");
    q.bind(1, id).bind(2, std::string_view(key)).bind(3, std::string_view(value)).run();
  }
  tx.commit();
}

// ——— cells ————————————————————————————————————————————————————————————————————————————————————————————————

void MapDatabase::write_cell(const std::string& map, const CellKey& key, const PointCloud& cell) {
  write_cells(map, {{key, &cell}});
}

void MapDatabase::write_cells(const std::string& map, const std::vector<std::pair<CellKey, const PointCloud*>>& cells,
                              std::optional<std::int64_t> expected_id) {
  require_writable("write cells of map '" + map + "'");
  {
    std::set<CellKey> seen;
    for (const auto& [key, cloud] : cells) {
      if (!cloud) throw Error(where(map, key) + ": null cloud");
      if (!seen.insert(key).second) throw Error(where(map, key) + ": appears twice in one write");
    }
  }
  // Validate and encode before taking the write lock (deflate is the slow part; other writers wait less).
  struct Encoded {
    std::vector<std::uint8_t> blob;
    Eigen::AlignedBox3f box;
    std::string error;
  };
  std::vector<Encoded> enc(cells.size());
  const CellCodecOptions codec{options_.compression_level, true};
  auto encode = [&](std::size_t c) {
    const PointCloud& cloud = *cells[c].second;
    if (cloud.empty()) return;
    try {
      const auto& P = cloud.points();
      for (Eigen::Index n = 0; n < P.cols(); ++n)
        if (!P.col(n).allFinite())
          throw Error("point " + std::to_string(n) + " has a non-finite position");
      enc[c].box = Eigen::AlignedBox3f(P.rowwise().minCoeff(), P.rowwise().maxCoeff());
      enc[c].blob = encode_cell(cloud, codec);
    } catch (const std::exception& e) {
      enc[c].error = e.what();
    }
  };
  // A slab of several cells (the voxel manager's unload) is encoded in parallel; one cell inline.
  if (cells.size() == 1) encode(0);
  else tbb::parallel_for(std::size_t{0}, cells.size(), encode);
  for (std::size_t c = 0; c < cells.size(); ++c)
    if (!enc[c].error.empty()) throw Error(where(map, cells[c].first) + ": " + enc[c].error);

  WriteTransaction tx(db_, name_, "writing cells of map '" + map + "'");
  const std::int64_t id = map_id(map);
  if (expected_id && id != *expected_id)  // (inside the write lock: no replacement can come between)
    throw Error(name_ + ": map '" + map + "' was replaced by another map of that name while in use: its cells are not written into the new one");
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const CellKey& k = cells[c].first;
    const std::string doing = "writing map '" + map + "' cell " + key_text(k);
    if (enc[c].blob.empty()) {
      Query q(st_->cell_delete, name_, doing);
      q.bind(1, id).bind(2, k.i).bind(3, k.j).bind(4, k.k).run();
      continue;
    }
    const auto& b = enc[c].box;
    Query q(st_->cell_upsert, name_, doing);
    q.bind(1, id).bind(2, k.i).bind(3, k.j).bind(4, k.k);
    q.bind(5, static_cast<std::int64_t>(cells[c].second->size())).bind(6, static_cast<std::int64_t>(enc[c].blob.size()));
    for (int a = 0; a < 3; ++a) {
      q.bind(7 + a, static_cast<double>(b.min()(a)));
      q.bind(10 + a, static_cast<double>(b.max()(a)));
    }
    q.bind_blob(13, enc[c].blob).run();
  }
  tx.commit();
}

namespace {
// Decodes a cell blob and checks it against its row; errors start with `where` (file, map, cell).
PointCloud decode_row(const std::string& where, std::int64_t points, std::int64_t bytes,
                      std::span<const std::uint8_t> blob) {
  PointCloud cloud;
  try {
    cloud = decode_cell(blob);
  } catch (const Error& e) {
    throw Error(where + ": " + e.what() + " (run `wiln map check`)");
  }
  if (cloud.size() != points)
    throw Error(where + ": point count differs (row says " + std::to_string(points) + ", blob holds " +
                std::to_string(cloud.size()) + ")");
  if (static_cast<std::int64_t>(blob.size()) != bytes)
    throw Error(where + ": blob size differs (row says " + std::to_string(bytes) + ", blob has " +
                std::to_string(blob.size()) + " bytes)");
  return cloud;
}
}  // namespace

std::optional<PointCloud> MapDatabase::read_cell(const std::string& map, const CellKey& key) const {
  Query q(st_->cell_select, name_, "reading map '" + map + "' cell " + key_text(key));
  q.bind(1, std::string_view(map)).bind(2, key.i).bind(3, key.j).bind(4, key.k);
  if (!q.step()) unknown_map(map);
  if (q.is_null(1)) return std::nullopt;
  return decode_row(where(map, key), q.i64(1), q.i64(2), q.blob(3));
}

std::vector<std::optional<PointCloud>> MapDatabase::read_cells(const std::string& map,
                                                               const std::vector<CellKey>& keys) const {
  // Blobs are read in one snapshot on this connection, then decoded in parallel (inflate is the slow part).
  struct Raw {
    bool present = false;
    std::int64_t points = 0, bytes = 0;
    std::vector<std::uint8_t> blob;
  };
  std::vector<Raw> raw(keys.size());
  {
    ReadScope rs(db_, name_);
    for (std::size_t c = 0; c < keys.size(); ++c) {
      const CellKey& key = keys[c];
      Query q(st_->cell_select, name_, "reading map '" + map + "' cell " + key_text(key));
      q.bind(1, std::string_view(map)).bind(2, key.i).bind(3, key.j).bind(4, key.k);
      if (!q.step()) unknown_map(map);
      if (q.is_null(1)) continue;
      raw[c].present = true;
      raw[c].points = q.i64(1);
      raw[c].bytes = q.i64(2);
      const auto b = q.blob(3);
      raw[c].blob.assign(b.begin(), b.end());
    }
  }
  std::vector<std::optional<PointCloud>> out(keys.size());
  std::vector<std::string> errors(keys.size());
  tbb::parallel_for(std::size_t{0}, keys.size(), [&](std::size_t c) {
    if (!raw[c].present) return;
    try {
      out[c] = decode_row(where(map, keys[c]), raw[c].points, raw[c].bytes, raw[c].blob);
    } catch (const std::exception& e) {
      errors[c] = e.what();
    }
    std::vector<std::uint8_t>().swap(raw[c].blob);
  });
  for (const auto& e : errors)
    if (!e.empty()) throw Error(e);
  return out;
}

std::vector<CellKey> MapDatabase::cell_keys(const std::string& map) const {
  ReadScope rs(db_, name_);
  return rows_of_map<CellKey>(st_->cell_keys, name_, map_id(map), "listing the cells of map '" + map + "'",
                              [](Query& q) { return cell_key(q); });
}

std::vector<CellEntry> MapDatabase::cell_entries(const std::string& map) const {
  ReadScope rs(db_, name_);
  return rows_of_map<CellEntry>(st_->cell_entries, name_, map_id(map), "listing the cells of map '" + map + "'", [](Query& q) {
    CellEntry e;
    e.key = cell_key(q);
    e.points = q.i64(3);
    e.bytes = q.i64(4);
    e.box = Eigen::AlignedBox3f(Eigen::Vector3f(static_cast<float>(q.real(5)), static_cast<float>(q.real(6)),
                                                static_cast<float>(q.real(7))),
                                Eigen::Vector3f(static_cast<float>(q.real(8)), static_cast<float>(q.real(9)),
                                                static_cast<float>(q.real(10))));
    return e;
  });
}

std::int64_t MapDatabase::cell_points(const std::string& map, const CellKey& key) const {
  Query q(st_->cell_points, name_, "reading map '" + map + "' cell " + key_text(key));
  q.bind(1, std::string_view(map)).bind(2, key.i).bind(3, key.j).bind(4, key.k);
  if (!q.step()) unknown_map(map);
  return q.is_null(1) ? 0 : q.i64(1);
}

void MapDatabase::erase_cell(const std::string& map, const CellKey& key) {
  require_writable("erase map '" + map + "' cell " + key_text(key));
  WriteTransaction tx(db_, name_, "erasing map '" + map + "' cell " + key_text(key));
  const std::int64_t id = map_id(map);
  {
    Query q(st_->cell_delete, name_, "erasing map '" + map + "' cell " + key_text(key));
    q.bind(1, id).bind(2, key.i).bind(3, key.j).bind(4, key.k).run();
  }
  tx.commit();
}

// ——— trajectories ——————————————————————————————————————————————————————————————————————————————————————————

void MapDatabase::write_trajectory(const std::string& map, const std::string& name, const ReferenceTrajectory& traj) {
  check_name("trajectory", name);
  if (const std::string p = trajectory_problem(traj); !p.empty())
    throw Error(name_ + ": map '" + map + "' trajectory '" + name + "': " + p);
  require_writable("write trajectory '" + name + "' of map '" + map + "'");
  const std::string doing = "writing trajectory '" + name + "' of map '" + map + "'";
  const TrajectoryInfo sum = summarize(name, traj);
  WriteTransaction tx(db_, name_, doing);
  const std::int64_t id = map_id(map);
  {
    std::optional<std::int64_t> old;
    {
      Query q(st_->traj_ids, name_, doing);
      q.bind(1, id).bind(2, std::string_view(name));
      if (q.step()) old = q.i64(0);
    }
    if (old) {
      Query a(st_->traj_delete_poses, name_, doing);
      a.bind(1, *old).run();
      Query b(st_->traj_delete, name_, doing);
      b.bind(1, *old).run();
    }
  }
  {
    Query q(st_->traj_insert, name_, doing);
    q.bind(1, id).bind(2, std::string_view(name)).bind(3, sum.poses).bind(4, sum.length).bind(5, sum.segments);
    q.bind(6, static_cast<std::int64_t>(trajectory_crc(traj))).bind(7, std::string_view(now_utc())).run();
  }
  const std::int64_t tid = sqlite3_last_insert_rowid(db_);
  for (std::size_t n = 0; n < traj.size(); ++n) {
    Query q(st_->pose_insert, name_, doing);
    q.bind(1, tid).bind(2, static_cast<std::int64_t>(n));
    const auto v = pose_values(traj[n]);
    for (int c = 0; c < 13; ++c) q.bind(3 + c, v[static_cast<std::size_t>(c)]);
    q.bind(16, traj[n].segment).bind(17, traj[n].direction).run();
  }
  tx.commit();
}

namespace {
// What a trajectory's row says of its poses (what `map info` shows), checked against the poses on every read.
struct TrajectoryHeader {
  std::int64_t poses = 0;
  std::uint32_t crc = 0;
  double length = 0;
  std::int64_t segments = 0;
  // Columns c, c+1, c+2, c+3 of q: poses, crc32, length, segments.
  static TrajectoryHeader read(Query& q, int c) {
    return {q.i64(c), static_cast<std::uint32_t>(q.i64(c + 1)), q.real(c + 2), q.i64(c + 3)};
  }
};

// Reads the pose rows of one trajectory; returns the problem ("" when sound). Rows must be seq 0..n-1 with
// real values; the checksum and the validity rules of write_trajectory then apply, and the row's length and
// segment count must be those of the poses.
std::string load_poses(Query& q, const TrajectoryHeader& header, ReferenceTrajectory& out) {
  const std::int64_t expected_poses = header.poses;
  out.clear();
  std::int64_t seq = 0;
  while (q.step()) {
    if (q.i64(0) != seq) return "pose " + std::to_string(seq) + " is missing";
    ReferencePose p;
    std::array<double, 13> v{};
    for (int c = 0; c < 13; ++c) {
      if (q.type(1 + c) != SQLITE_FLOAT) return "pose " + std::to_string(seq) + ": a value is not a real number";
      v[static_cast<std::size_t>(c)] = q.real(1 + c);
    }
    p.t = v[0];
    p.pose = Isometry3::Identity();
    p.pose.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    Eigen::Matrix3d R;
    R << v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11], v[12];
    p.pose.linear() = R;
    p.segment = static_cast<std::int32_t>(q.i64(14));
    p.direction = static_cast<std::int32_t>(q.i64(15));
    out.push_back(p);
    ++seq;
  }
  if (seq != expected_poses)
    return "holds " + std::to_string(seq) + " poses, its header says " + std::to_string(expected_poses);
  if (trajectory_crc(out) != header.crc) return "checksum mismatch";
  if (std::string p = trajectory_problem(out); !p.empty()) return p;
  const TrajectoryInfo sum = summarize("", out);  // the same sums in the same order as when it was written
  if (!(std::abs(sum.length - header.length) <= 1e-9 * std::max(1.0, sum.length)))
    return "its header says " + std::to_string(header.length) + " m long, its poses are " + std::to_string(sum.length) + " m";
  if (sum.segments != header.segments)
    return "its header says " + std::to_string(header.segments) + " segments, its poses have " + std::to_string(sum.segments);
  return "";
}
}  // namespace

ReferenceTrajectory MapDatabase::read_trajectory(const std::string& map, const std::string& name) const {
  ReadScope rs(db_, name_);
  const std::string doing = "reading trajectory '" + name + "' of map '" + map + "'";
  const std::int64_t id = map_id(map);
  std::int64_t tid = 0;
  TrajectoryHeader header;
  {
    Query q(st_->traj_select, name_, doing);
    q.bind(1, id).bind(2, std::string_view(name));
    if (!q.step()) {
      const auto names = trajectories(map);
      throw Error(name_ + ": map '" + map + "' has no trajectory '" + name + "' (" +
                  (names.empty() ? std::string("it has none") : "trajectories: " + join(names)) + ")");
    }
    tid = q.i64(0);
    header = TrajectoryHeader::read(q, 1);
  }
  ReferenceTrajectory traj;
  Query q(st_->pose_select, name_, doing);
  q.bind(1, tid);
  if (const std::string p = load_poses(q, header, traj); !p.empty())
    throw Error(name_ + ": map '" + map + "' trajectory '" + name + "' is damaged: " + p + " (run `wiln map check`)");
  return traj;
}

std::vector<std::string> MapDatabase::trajectories(const std::string& map) const {
  ReadScope rs(db_, name_);
  return rows_of_map<std::string>(st_->traj_names, name_, map_id(map), "listing the trajectories of map '" + map + "'",
                                  [](Query& q) { return q.text(0); });
}

std::vector<TrajectoryInfo> MapDatabase::trajectory_infos(const std::string& map) const {
  ReadScope rs(db_, name_);
  return rows_of_map<TrajectoryInfo>(st_->traj_infos, name_, map_id(map), "listing the trajectories of map '" + map + "'", [](Query& q) {
    TrajectoryInfo t;
    t.name = q.text(0);
    t.poses = q.i64(1);
    t.length = q.real(2);
    t.segments = static_cast<std::int32_t>(q.i64(3));
    t.created_utc = q.text(4);
    t.t_start = q.real(5);
    t.t_end = q.real(6);
    return t;
  });
}

// ——— check ————————————————————————————————————————————————————————————————————————————————————————————————

CheckReport MapDatabase::check() const {
  CheckReport r;
  auto fail_sqlite = [&](const std::string& what) {
    r.sqlite_ok = false;
    r.sqlite_message += (r.sqlite_message.empty() ? "" : "; ") + what;
  };
  try {
    Statement s(db_, "PRAGMA integrity_check", name_);
    Query q(s, name_, "checking integrity");
    std::vector<std::string> lines;
    while (q.step()) lines.push_back(q.text(0));
    if (!(lines.size() == 1 && lines[0] == "ok")) {
      std::string msg;
      for (const auto& l : lines) msg += (msg.empty() ? "" : "; ") + l;
      fail_sqlite(msg.empty() ? std::string("integrity_check returned nothing") : msg);
    }
  } catch (const Error& e) {
    fail_sqlite(e.what());
  }

  ReadScope rs(db_, name_);
  // Keys first (from the primary-key index), then one cell at a time: a damaged page then costs only the
  // cells on it, not the rest of the scan.
  struct Row {
    std::int64_t map_id;
    std::string map;
    CellKey key;
    double cell_size = 0;  // the map's (0 when the map row is missing)
  };
  std::vector<Row> rows;
  try {
    Statement s(db_,
                "SELECT c.map_id, m.name, c.i, c.j, c.k, m.cell_size FROM cells c LEFT JOIN maps m ON m.id = c.map_id "
                "ORDER BY c.map_id, c.i, c.j, c.k",
                name_);
    Query q(s, name_, "listing every cell");
    while (q.step())
      rows.push_back({q.i64(0), q.is_null(1) ? std::string() : q.text(1),
                      {static_cast<std::int32_t>(q.i64(2)), static_cast<std::int32_t>(q.i64(3)),
                       static_cast<std::int32_t>(q.i64(4))},
                      q.is_null(5) ? 0.0 : q.real(5)});
  } catch (const Error& e) {
    fail_sqlite(std::string("cell listing stopped: ") + e.what());
  }
  Statement cell(db_,
                 "SELECT points, bytes, x_min, y_min, z_min, x_max, y_max, z_max, blob FROM cells "
                 "WHERE map_id = ?1 AND i = ?2 AND j = ?3 AND k = ?4",
                 name_);
  // Rows are fetched on this connection a batch at a time, and decoded in parallel.
  struct Fetched {
    std::string problem;  // set when the row itself is missing or unreadable
    std::int64_t points = 0, bytes = 0;
    double box[6] = {};
    std::vector<std::uint8_t> blob;
    CellKey key;
    double cell_size = 0;
  };
  constexpr std::size_t kBatch = 16;
  for (std::size_t b0 = 0; b0 < rows.size(); b0 += kBatch) {
    const std::size_t b1 = std::min(rows.size(), b0 + kBatch);
    std::vector<Fetched> f(b1 - b0);
    for (std::size_t n = b0; n < b1; ++n) {
      const Row& row = rows[n];
      Fetched& x = f[n - b0];
      x.key = row.key;
      x.cell_size = row.cell_size;
      if (row.map.empty()) {
        x.problem = "belongs to no map (map id " + std::to_string(row.map_id) + " is missing)";
        continue;
      }
      try {
        Query q(cell, name_, "reading map '" + row.map + "' cell " + key_text(row.key));
        q.bind(1, row.map_id).bind(2, row.key.i).bind(3, row.key.j).bind(4, row.key.k);
        if (!q.step()) {
          x.problem = "listed by the index but missing from the table";
          continue;
        }
        x.points = q.i64(0);
        x.bytes = q.i64(1);
        for (int a = 0; a < 6; ++a) x.box[a] = q.real(2 + a);
        const auto blob = q.blob(8);
        x.blob.assign(blob.begin(), blob.end());
      } catch (const Error& e) {
        x.problem = std::string("unreadable: ") + e.what();
      }
    }
    tbb::parallel_for(std::size_t{0}, f.size(), [&](std::size_t n) {
      Fetched& x = f[n];
      if (!x.problem.empty()) return;
      PointCloud c;
      try {
        c = decode_cell(x.blob);
      } catch (const Error& e) {
        x.problem = e.what();
        return;
      } catch (const std::exception& e) {  // std::bad_alloc from sizes a damaged header still makes plausible
        x.problem = std::string("cannot be decoded: ") + e.what();
        return;
      }
      if (c.size() != x.points) {
        x.problem = "point count differs (row says " + std::to_string(x.points) + ", blob holds " + std::to_string(c.size()) + ")";
      } else if (static_cast<std::int64_t>(x.blob.size()) != x.bytes) {
        x.problem = "blob size differs (row says " + std::to_string(x.bytes) + ", blob has " + std::to_string(x.blob.size()) + ")";
      } else {
        const Eigen::Vector3f lo = c.points().rowwise().minCoeff(), hi = c.points().rowwise().maxCoeff();
        for (int a = 0; a < 3; ++a)
          if (static_cast<float>(x.box[a]) != lo(a) || static_cast<float>(x.box[3 + a]) != hi(a))
            x.problem = "bounding box in the row differs from the points";
        // The points must lie in the cell the key names (what the loader requires). A thousandth of a cell of
        // slack: the loader's voxel arithmetic in float may put a point on the border on either side.
        const double v = x.cell_size, slack = 1e-3 * v;
        const int key[3] = {x.key.i, x.key.j, x.key.k};
        if (x.problem.empty() && v > 0 && c.size() > 0)
          for (int a = 0; a < 3; ++a)
            if (lo(a) < key[a] * v - slack || hi(a) > (key[a] + 1) * v + slack) {
              x.problem = "points lie outside the cell its key names (cell size " + std::to_string(v) + " m)";
              break;
            }
      }
    });
    for (std::size_t n = b0; n < b1; ++n) {
      ++r.cells_checked;
      const Row& row = rows[n];
      if (!f[n - b0].problem.empty())
        r.damaged_cells.push_back({row.map.empty() ? "#" + std::to_string(row.map_id) : row.map, row.key, f[n - b0].problem});
    }
  }

  struct Traj {
    std::int64_t id;
    TrajectoryHeader header;
    std::string label;
  };
  std::vector<Traj> trajs;
  try {
    Statement s(db_,
                "SELECT t.id, t.poses, t.crc32, t.length, t.segments, m.name, t.name, t.map_id FROM trajectories t "
                "LEFT JOIN maps m ON m.id = t.map_id ORDER BY m.name, t.name",
                name_);
    Query q(s, name_, "listing every trajectory");
    while (q.step())
      trajs.push_back({q.i64(0), TrajectoryHeader::read(q, 1),
                       (q.is_null(5) ? "#" + std::to_string(q.i64(7)) : q.text(5)) + "/" + q.text(6)});
  } catch (const Error& e) {
    fail_sqlite(std::string("trajectory listing stopped: ") + e.what());
  }
  Statement poses(db_,
                  "SELECT seq, t, x, y, z, r00, r01, r02, r10, r11, r12, r20, r21, r22, segment, direction "
                  "FROM trajectory_poses WHERE trajectory_id = ?1 ORDER BY seq",
                  name_);
  for (const Traj& t : trajs) {
    ++r.trajectories_checked;
    try {
      Query q(poses, name_, "reading trajectory " + t.label);
      q.bind(1, t.id);
      ReferenceTrajectory traj;
      if (const std::string p = load_poses(q, t.header, traj); !p.empty())
        r.damaged_trajectories.push_back(t.label + ": " + p);
    } catch (const Error& e) {
      r.damaged_trajectories.push_back(t.label + ": unreadable: " + e.what());
    }
  }
  return r;
}

// ——— snapshots ————————————————————————————————————————————————————————————————————————————————————————————

MapDatabase::ReadSnapshot::ReadSnapshot(const MapDatabase& db) : db_(db) {
  if (!sqlite3_get_autocommit(db_.db_)) return;  // inside another snapshot: share it
  detail::exec(db_.db_, "BEGIN", db_.name_, "starting a snapshot");
  try {
    // A deferred transaction takes its snapshot at the first read: read now.
    Statement s(db_.db_, "SELECT count(*) FROM wiln_format", db_.name_);
    Query q(s, db_.name_, "starting a snapshot");
    q.run();
  } catch (...) {
    sqlite3_exec(db_.db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  active_ = true;
}

MapDatabase::ReadSnapshot::~ReadSnapshot() {
  if (active_) sqlite3_exec(db_.db_, "COMMIT", nullptr, nullptr, nullptr);
}

}  // namespace wiln::store

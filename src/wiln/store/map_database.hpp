#pragma once
// The map database (report §3.3–3.4, issue 4): one SQLite file holding any number of named maps, each with its
// cells (v_s-sized voxels of map points with every descriptor: normals, dynamic probability…), its reference
// trajectories, and metadata. WAL mode; every write is one transaction, so a process killed at any instant leaves
// every committed cell readable. The format version is checked on open: a newer or foreign file is refused.
//
// One MapDatabase is one SQLite connection: use it from one thread at a time. Other threads or processes open
// their own (readers proceed while one writer works).
//
// Durability (docs/store.md): a write that has returned survives the writer being killed (SIGKILL, crash) in
// either synchronous mode; with StoreOptions::synchronous_full (the default) it also survives power loss
// (one fsync of the write-ahead log per transaction, on a disk that honours fsync). With it off (SQLite's
// synchronous=NORMAL in WAL) the last transactions before a power cut may be lost, never half-written.
#include <compare>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "wiln/core/point_cloud.hpp"
#include "wiln/core/reference_path.hpp"

struct sqlite3;

namespace wiln::store {

inline constexpr int kFormatVersion = 1;
inline constexpr std::int32_t kApplicationId = 0x57494C4E;  // PRAGMA application_id: "WILN"

struct CellKey {
  std::int32_t i = 0, j = 0, k = 0;  // cell index = floor(coordinate / v_s) per axis (ALGORITHMS.md §5)
  auto operator<=>(const CellKey&) const = default;
};

struct MapMetadata {
  double cell_size = 20.0;      // v_s, m
  std::string sensor;           // e.g. "Robosense RS-32 (simulated)"
  std::string config_yaml;      // the configuration the map was built with
  std::map<std::string, std::string> extra;  // free key/value pairs (world seed, path, weather…)
};

struct MapInfo {
  std::string name;
  MapMetadata metadata;
  std::string created_utc;      // ISO 8601
  std::int64_t cells = 0, points = 0;
  std::int64_t bytes = 0;       // compressed cell bytes
  std::vector<std::string> trajectories;
};

// Per-trajectory summary (MapDatabase::trajectory_infos).
struct TrajectoryInfo {
  std::string name;
  std::int64_t poses = 0;
  double length = 0;            // m, sum of 3-D distances between consecutive poses
  double t_start = 0, t_end = 0;
  std::int32_t segments = 0;    // number of distinct segments
  std::string created_utc;
};

// Per-cell summary without decoding the blob (MapDatabase::cell_entries).
struct CellEntry {
  CellKey key;
  std::int64_t points = 0, bytes = 0;
  Eigen::AlignedBox3f box;      // bounding box of the cell's points, stored beside the blob
};

struct FileInfo {
  int format_version = 0;
  std::string created_utc, created_by;
};

// Connection settings (config section `store:`, config/wiln.yaml; store_config.hpp reads it).
struct StoreOptions {
  int compression_level = 1;    // zlib level of cell blobs, 0..9 (1: see cell_codec.hpp)
  bool synchronous_full = true; // fsync the WAL at every commit (power-loss durable); false: SQLite NORMAL
  double busy_timeout = 10.0;   // s a connection waits for another's write lock before failing
};

struct CellDamage {
  std::string map;
  CellKey key;
  std::string problem;          // "checksum mismatch", "truncated blob", "point count differs"…
};

struct CheckReport {
  bool sqlite_ok = true;        // PRAGMA integrity_check
  std::string sqlite_message;
  std::int64_t cells_checked = 0, trajectories_checked = 0;
  std::vector<CellDamage> damaged_cells;
  std::vector<std::string> damaged_trajectories;
  bool sound() const { return sqlite_ok && damaged_cells.empty() && damaged_trajectories.empty(); }
};

class MapDatabase {
 public:
  enum class Access { ReadOnly, ReadWrite };  // ReadWrite creates the file when missing
  // Throws wiln::Error naming the file: missing (read-only), not SQLite, truncated, foreign schema, newer version.
  MapDatabase(const std::filesystem::path& file, Access access);
  MapDatabase(const std::filesystem::path& file, Access access, const StoreOptions& options);
  ~MapDatabase();
  MapDatabase(const MapDatabase&) = delete;
  MapDatabase& operator=(const MapDatabase&) = delete;

  const std::filesystem::path& file() const { return file_; }
  Access access() const { return access_; }
  FileInfo file_info() const;

  // Maps. create_map throws if the name exists unless replace (then the old map is removed in the same transaction).
  void create_map(const std::string& name, const MapMetadata& metadata, bool replace = false);
  bool has_map(const std::string& name) const;
  MapInfo info(const std::string& name) const;  // throws for an unknown map, listing the known ones
  std::vector<MapInfo> maps() const;
  void remove_map(const std::string& name);
  // Renames map `from` to `to` in one transaction. When `to` exists: throws unless replace, else removes it in
  // that same transaction (so a replacement built under another name takes the old map's place atomically: a
  // reader sees the old map or the new one, never neither).
  void rename_map(const std::string& from, const std::string& to, bool replace = false);
  // The name a replacement of map `name` is built under until it is complete (then rename_map(…, name, true)):
  // a build or teach that fails or is interrupted leaves the old map as it was.
  // (Names are limited to 256 bytes; a staging name may exceed that by its suffix, so that any map can be replaced.)
  static constexpr std::string_view kStagingSuffix = " (replacement in progress)";
  static std::string staging_name(const std::string& name) { return name + std::string(kStagingSuffix); }
  // The name a build or teach of map `name` writes under: its staging name when it replaces an existing map.
  std::string name_to_build(const std::string& name, bool replace) const {
    return replace && has_map(name) ? staging_name(name) : name;
  }
  void set_metadata(const std::string& map, const std::string& key, const std::string& value);
  // The map's id: never reused in a file, so it tells a map from a later map of the same name (a replacement).
  // Throws for an unknown map.
  std::int64_t map_id(const std::string& map) const;
  std::optional<std::int64_t> find_map_id(const std::string& map) const;  // nullopt for an unknown map

  // Cells: a PointCloud with any descriptors, stored bit-exact (compressed, checksummed). Writing a key again
  // replaces it; an empty cloud erases the cell. write_cells is one transaction.
  void write_cell(const std::string& map, const CellKey& key, const PointCloud& cell);
  // `expected_id`: refuse (in the same transaction) when `map` is no longer the map of that id (it was replaced).
  void write_cells(const std::string& map, const std::vector<std::pair<CellKey, const PointCloud*>>& cells,
                   std::optional<std::int64_t> expected_id = std::nullopt);
  std::optional<PointCloud> read_cell(const std::string& map, const CellKey& key) const;  // throws if damaged
  // Several cells from one snapshot, decoded in parallel (e.g. a slab the voxel manager loads); result[i]
  // is keys[i]'s cell or nullopt. Throws for the first damaged one.
  std::vector<std::optional<PointCloud>> read_cells(const std::string& map, const std::vector<CellKey>& keys) const;
  std::vector<CellKey> cell_keys(const std::string& map) const;
  std::int64_t cell_points(const std::string& map, const CellKey& key) const;  // 0 when absent
  void erase_cell(const std::string& map, const CellKey& key);

  // Reference trajectories, several per map ("path" by convention for the teach's own).
  void write_trajectory(const std::string& map, const std::string& name, const ReferenceTrajectory& trajectory);
  ReferenceTrajectory read_trajectory(const std::string& map, const std::string& name) const;
  std::vector<std::string> trajectories(const std::string& map) const;
  std::vector<TrajectoryInfo> trajectory_infos(const std::string& map) const;

  // Keys, counts, sizes and point bounding boxes of every cell (ordered by key), without decoding.
  std::vector<CellEntry> cell_entries(const std::string& map) const;

  // PRAGMA integrity_check, then every cell decoded (and its point count, size and bounding box compared with
  // its row) and every trajectory validated against its checksum.
  CheckReport check() const;

  // Every read between construction and destruction sees one committed state of the file, however many
  // writes other connections commit meanwhile (e.g. loading a window of cells). Writes through this
  // connection are refused while it lives. Nested snapshots share the outermost one.
  class ReadSnapshot {
   public:
    explicit ReadSnapshot(const MapDatabase& db);
    ~ReadSnapshot();
    ReadSnapshot(const ReadSnapshot&) = delete;
    ReadSnapshot& operator=(const ReadSnapshot&) = delete;

   private:
    const MapDatabase& db_;
    bool active_ = false;
  };

 private:
  void return_free_pages();  // PRAGMA incremental_vacuum after a removal; failure is harmless and ignored
  // Deletes map `id` with its cells, trajectories and metadata; inside the caller's write transaction.
  void delete_map_rows(std::int64_t id, const std::string& what);
  void open();
  void identify_and_prepare();
  void initialize_schema();
  void verify_format();
  void require_writable(const std::string& doing) const;
  [[noreturn]] void unknown_map(const std::string& map) const;
  std::string where(const std::string& map, const CellKey& key) const;

  std::filesystem::path file_;
  std::string name_;  // file_ as text, for messages
  Access access_;
  StoreOptions options_;
  sqlite3* db_ = nullptr;
  struct Statements;
  std::unique_ptr<Statements> st_;
};

}  // namespace wiln::store

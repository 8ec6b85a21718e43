#pragma once
// Offline map building (`wiln map build --scans DIR --poses POSES.tum --db DB --name MAP [--register]`; the CLI
// parses the folder and the TUM file): scans in their sensor frame with poses T_map_sensor go through the mapper
// (ρ insertion, normals, dynamic filter) and the voxel manager into a map of the database. With registration,
// each scan is first refined by registration::Icp against the local map's reference, starting from its given
// pose corrected by the previous scan's correction (the given poses are odometry: their drift carries over).
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/mapping/cell_storage.hpp"
#include "wiln/mapping/mapper.hpp"
#include "wiln/mapping/mapping_config.hpp"
#include "wiln/registration/icp.hpp"
#include "wiln/store/map_database.hpp"

namespace wiln::mapping {

struct OfflineScan {
  PointCloud cloud;                          // sensor frame, deskewed
  Isometry3 T_map_sensor = Isometry3::Identity();  // given pose (the prior when registering)
};
// Returns the next scan, or nullopt at the end (scans are read one at a time: RAM holds one scan).
using ScanSource = std::function<std::optional<OfflineScan>()>;
// A source over scans already in memory.
ScanSource scans_from(std::vector<OfflineScan> scans);

struct OfflineOptions {
  MappingConfig mapping;                     // update condition, ρ, normals, dynamic filter…
  bool register_scans = false;
  registration::IcpConfig icp;               // used when register_scans
  // A scan whose registration fails (not usable: no matches, bound checker…): stop with wiln::Error naming the
  // scan (true), or leave it out of the map and go on (false; reported per scan).
  bool stop_on_failure = true;
  // Registration uses a reference snapshot at most this many map updates old (0: the map as it is, built
  // synchronously for each scan: deterministic; larger values let snapshots build in the background).
  std::uint64_t reference_max_age = 0;
  // The database's connection settings (the configuration's `store:` section: compression, synchronous,
  // busy timeout), used by the overload that writes into a database file.
  store::StoreOptions store;
  std::function<void(std::size_t scans_done)> progress;
};

struct OfflineScanResult {
  std::size_t index = 0;
  Isometry3 pose_in = Isometry3::Identity();   // as given
  Isometry3 pose_out = Isometry3::Identity();  // as inserted (refined when registered)
  bool registered = false;                     // ICP ran and its result was used
  bool skipped = false;                        // left out (failed registration with stop_on_failure = false)
  std::string stop_reason;                     // registration::to_string(StopReason), "" without registration
  double residual = 0, overlap = 0;
  int iterations = 0;
  std::int64_t inserted = 0, removed = 0;
  double update_ms = 0, registration_ms = 0;
};

struct OfflineResult {
  std::vector<OfflineScanResult> scans;
  std::size_t skipped = 0;
  std::int64_t map_points = 0;   // in the storage after the final flush
  std::int64_t cells = 0;
  double seconds = 0;
};

// Into any cell storage (must be writable; cells it holds already are part of the map and may be extended).
OfflineResult build_map_offline(const ScanSource& scans, std::shared_ptr<CellStorage> storage,
                                const OfflineOptions& options);
// Into map `name` of the database file `db` (created when missing). The map is created with `metadata` (its
// cell_size must equal options.mapping.cell_size); an existing map is refused unless `replace`. Throws
// wiln::Error naming the problem. A replacement is built under store::MapDatabase::staging_name(name) and
// takes the old map's place in one transaction once built and `complete` (called with the database and the name
// the map is built under: trajectories, metadata) has run: a build that fails leaves the old map as it was.
using CompleteMap = std::function<void(store::MapDatabase&, const std::string& map, const OfflineResult&)>;
OfflineResult build_map_offline(const ScanSource& scans, const std::filesystem::path& db, const std::string& name,
                                const store::MapMetadata& metadata, const OfflineOptions& options,
                                bool replace = false, const CompleteMap& complete = {});

}  // namespace wiln::mapping

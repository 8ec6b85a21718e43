#pragma once
// Large-scale mapping (report §3.3–3.4): the local map in the map frame 𝒢, kept up to date scan by scan in
// teach, read-only in repeat, with cells moving between RAM and a CellStorage (the map database) around the
// sensor, and an ICP reference always ready for the next registration.
//
// Per sweep, the teach pipeline does
//     auto ref = mapper.reference();                 // latest completed snapshot (null before the first scan)
//     icp.set_reference(ref); result = icp.register_reading(scan, prior);
//     mapper.update(scan, result.transform, result.overlap);   // T_map_sensor
// and the repeat pipeline the same with mapper.localize(T_map_sensor) instead of update().
//
// update(): (1) the voxel manager follows the sensor; (2) the update condition (every scan by default) decides
// whether the scan enters the map; (3) the dynamic-point filter updates, by ray tracing, the probability of the
// map points within the sensor range and removes those above τ_d; (4) the scan's points farther than ρ from
// the map (and from each other) are appended; (5) normals are computed for the new points and recomputed for
// the old points whose n_n-neighbourhood changed; (6) a new reference snapshot is requested. See
// docs/mapping.md for the design and measured costs.
#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <shared_mutex>

#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/mapping/cell_storage.hpp"
#include "wiln/mapping/dynamic_filter.hpp"
#include "wiln/mapping/local_map.hpp"
#include "wiln/mapping/map_normals.hpp"
#include "wiln/mapping/mapping_config.hpp"
#include "wiln/mapping/reference_builder.hpp"
#include "wiln/mapping/voxel_manager.hpp"

namespace wiln::mapping {

struct MapUpdateStats {
  bool updated = false;              // the update condition admitted the scan
  std::int64_t scan_points = 0;      // after the input filters and the sensor range
  std::int64_t inserted = 0;         // new map points (ρ test passed)
  std::int64_t removed = 0;          // dynamic points removed
  std::int64_t normals = 0;          // normals computed (new + old with a changed neighbourhood)
  std::int64_t degenerate = 0;       // of those, degenerate neighbourhoods
  std::int64_t dirty = 0;            // old points whose neighbourhood changed
  std::int64_t normal_searches = 0;  // normals needing a neighbour search of their own (sparse neighbourhoods)
  std::int64_t normals_waiting = 0;  // old points dirtied, their normal due in a later update (recompute_delay)
  DynamicFilterStats dynamic;
  std::int64_t map_points = 0;       // local map after the update
  std::int64_t loaded_cells = 0;
  bool rewindowed = false;
  // CPU time of the calling thread per stage (what one core spends; the workers are not counted), ms; and the
  // whole update's wall time and CPU time.
  double voxel_ms = 0, dynamic_ms = 0, insert_ms = 0, normals_ms = 0;
  double total_ms = 0, cpu_ms = 0;
};

class Mapper {
 public:
  // Teach: `storage` must be writable; cells already in it are part of the map (a teach may extend a map).
  // Repeat: the storage is only read.
  Mapper(const MappingConfig& config, std::shared_ptr<CellStorage> storage, MapMode mode);
  ~Mapper();
  Mapper(const Mapper&) = delete;
  Mapper& operator=(const Mapper&) = delete;

  const MappingConfig& config() const { return config_; }
  MapMode mode() const { return mode_; }

  // The latest completed reference snapshot: usable by registration::Icp::set_reference(shared_ptr). Null until
  // the map has points near the sensor. Never waits for a build.
  std::shared_ptr<const registration::Reference> reference() const;
  // The same, but waits until the snapshot reflects every map change except at most the last `max_age` ones
  // (0: fully up to date; deterministic, used offline and in tests).
  std::shared_ptr<const registration::Reference> reference(std::uint64_t max_age);
  ReferenceSnapshot reference_snapshot() const;
  // Map changes so far (updates that changed the map, cells attached or detached).
  std::uint64_t map_version() const { return version_; }

  // Teach: merges `scan` (sensor frame, deskewed, any resolution; NaN / (0,0,0) points are dropped) taken at
  // T_map_sensor. `overlap` is the registration's (needed by the overlap update condition). `stamp` defaults to
  // scan.stamp (delay condition). Throws wiln::Error in repeat, for a non-finite pose, or when a worker failed.
  MapUpdateStats update(const PointCloud& scan, const Isometry3& T_map_sensor, std::optional<double> overlap = {});
  // Repeat (or a teach scan that must not enter the map): only follows the sensor with the voxel manager.
  // The first call loads the initial window and builds the first reference before returning.
  void localize(const Isometry3& T_map_sensor);

  // Teach: completes every pending normal (recompute_delay), writes every loaded cell that changed and waits for
  // the storage (end of a teach). The map stays.
  void flush();
  // Teach: starts writing the changed loaded cells in the background (crash safety during a long teach).
  void checkpoint();
  // The local map (every descriptor), and the global map = local map + every stored cell not loaded.
  PointCloud local_map_cloud() const;
  PointCloud global_map();
  std::int64_t local_points() const;
  std::size_t loaded_cells() const;
  VoxelManager::Stats voxel_stats() const { return voxels_.stats(); }
  const CellWindow& window() const { return voxels_.window(); }
  // Blocks until the voxel manager's queued reads / writes are done and reads are attached (tests).
  void sync();

  // Direct access for tests and benchmarks (single-threaded use only).
  LocalMap& local_map_for_testing() { return map_; }

 private:
  bool should_update(const Isometry3& T, double stamp, std::optional<double> overlap) const;
  void follow(const Eigen::Vector3d& sensor, MapUpdateStats* stats);  // voxel manager; caller holds the lock
  // Once per sweep (and after cells were attached): asks the builder for a snapshot when the rule says so.
  void maybe_request_reference(const Eigen::Vector3d& sensor, bool cells_changed);
  void request_reference(const Eigen::Vector3d& center);
  void initial_load(const Eigen::Vector3d& sensor);
  void check_pose(const Isometry3& T) const;
  // Computes every pending normal (recompute_delay) of the given cells, or of the whole map; caller holds the lock
  // exclusively.
  void complete_normals(const std::vector<CellKey>* cells = nullptr);

  MappingConfig config_;
  MapMode mode_;
  GridGeometry geometry_;
  mutable std::shared_mutex mutex_;  // exclusive while the map changes; shared while a worker copies it
  LocalMap map_;
  VoxelManager voxels_;
  DynamicPointFilter dynamic_;
  std::unique_ptr<ReferenceBuilder> builder_;
  std::uint64_t version_ = 0;
  std::uint64_t requested_ = 0;              // the map version of the last snapshot request
  std::uint64_t sweeps_since_request_ = 0;   // maybe_request_reference calls since it
  Eigen::Vector3d requested_center_ = Eigen::Vector3d::Zero();
  bool started_ = false;
  bool have_update_ = false;
  Eigen::Vector3d last_update_position_ = Eigen::Vector3d::Zero();
  double last_update_stamp_ = 0;
  std::uint64_t updates_ = 0;         // updates that entered the map (MapPoint::dirty_since counts them)
  std::vector<Eigen::Vector3f> changed_;  // positions inserted or removed in this update
};

}  // namespace wiln::mapping

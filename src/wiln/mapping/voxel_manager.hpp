#pragma once
// The voxel manager (report §3.3, Fig. 4; ALGORITHMS.md §5; Ren et al. 2021): keeps in RAM only the cells of the
// window around the sensor (cell_window.hpp) and moves the others to a CellStorage — the map database on disk
// in wiln — so that RAM holds the local map whatever the size of the whole map.
//
// Reading and writing cells happens on a worker thread with its own storage connection: the caller only
// detaches cells (O(1) pointer moves) and attaches the ones the worker has read, so neither the registration nor
// the map update waits for the disk. The window's two-cell buffer gives the worker 20 m of driving to read a
// leading cell before the sensor range reaches it; should it not be done, the mapper waits for exactly the
// cells it needs (counted in Stats::load_waits; docs/mapping.md measures that it does not happen).
//
// Teach (MapMode::Teach): cells leaving the window are written, then dropped; flush() writes every loaded cell
// that changed. Repeat (MapMode::Repeat): the storage is only read; leaving cells are dropped.
//
// Threading: every method is called from one thread (the mapper's). Errors of the worker reading a cell (a
// damaged cell, an unreadable storage) are rethrown as wiln::Error by the next call. A failed *write* (the
// database locked by another writer beyond its busy timeout, a full disk) loses nothing: the cells stay in
// memory (Stats::cells_unwritten), are written again at the next re-windowing and by flush(), come back into
// the map if the window returns to them, and flush() throws while any remain.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <shared_mutex>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "wiln/mapping/cell_storage.hpp"
#include "wiln/mapping/cell_window.hpp"
#include "wiln/mapping/local_map.hpp"
#include "wiln/mapping/mapping_config.hpp"

namespace wiln::mapping {

enum class MapMode { Teach, Repeat };

class VoxelManager {
 public:
  struct Stats {
    std::int64_t rewindows = 0;
    std::int64_t cells_loaded = 0, points_loaded = 0;        // attached from storage
    std::int64_t cells_unloaded = 0, points_unloaded = 0;    // detached (teach: written)
    std::int64_t cells_written = 0;                          // by unloads, flushes and checkpoints
    std::int64_t load_waits = 0;                             // the mapper needed a cell still being read
    double load_wait_ms = 0;                                 // time spent waiting for those
    std::int64_t backpressure_waits = 0;                     // the writer fell behind (RAM bound)
    std::int64_t write_failures = 0;                         // write jobs that failed (their cells kept)
    std::int64_t cells_unwritten = 0;                        // cells held in memory after a failed write
  };

  // `storage` is used from the worker thread only while the manager lives. Repeat needs no writable storage;
  // teach does (wiln::Error otherwise).
  VoxelManager(const MappingConfig& config, std::shared_ptr<CellStorage> storage, MapMode mode);
  ~VoxelManager();  // finishes queued writes (errors then are lost: call flush() first to see them)
  VoxelManager(const VoxelManager&) = delete;
  VoxelManager& operator=(const VoxelManager&) = delete;

  MapMode mode() const { return mode_; }
  const GridGeometry& geometry() const { return geometry_; }
  const CellWindow& window() const { return window_; }
  Stats stats() const;

  // Follows the sensor (map frame). When the window changes: detaches the map's cells outside it (teach: queued
  // for writing) and queues reads of the stored cells entering it. Also attaches finished reads. The caller
  // holds the map exclusively. Returns true when the window changed. `before_unload` (optional) gets the keys of
  // the cells about to leave while they and their neighbours are all still in the map (the mapper completes
  // their pending normals there).
  bool move_to(const Eigen::Vector3d& sensor, LocalMap& map,
               const std::function<void(const std::vector<CellKey>&)>& before_unload = {});
  // Attaches the cells the worker has read (still in the window and not in the map). Returns how many.
  int attach_loaded(LocalMap& map);
  // Waits until every stored cell intersecting `box` (map frame) is in the map (the mapper calls this before
  // inserting points there, so that a new point never lands in a cell whose stored points are not loaded).
  void ensure_loaded(const Eigen::AlignedBox3d& box, LocalMap& map);
  // True while reads are queued or in progress.
  bool loading() const;
  // Blocks until every queued job is done (reads are then attached by the next attach_loaded / move_to).
  void wait_idle();

  // Teach: writes every loaded cell that changed since it was loaded or last written, and every cell an earlier
  // write failed to store, and waits for the storage. The map stays loaded. Throws wiln::Error if any write
  // failed (nothing is lost: a later flush writes them again).
  void flush(const LocalMap& map);
  // Teach: queues the same writes without waiting; the worker serializes each cell under a shared lock of
  // `mutex` (the one the caller takes exclusively while modifying `map`), one cell at a time.
  void checkpoint(const LocalMap& map, std::shared_mutex& mutex);

  // Keys of every stored cell (as the storage will hold them once queued writes are done).
  const std::set<CellKey>& stored_keys() const { return stored_; }
  // Reads stored cells not in `exclude` through the worker, in key order (the global map's stored part).
  PointCloud read_stored(const std::set<CellKey>& exclude);

  void rethrow_if_failed();

 private:
  struct Job {
    enum class Kind { Read, Write, Drop, Sync, Checkpoint, ReadAll } kind = Kind::Sync;
    std::vector<CellKey> keys;                               // Read
    std::vector<std::unique_ptr<Cell>> cells;                // Write (serialize + write), Drop
    std::vector<std::pair<CellKey, PointCloud>> clouds;      // Write (already serialized, still in the map)
    std::vector<std::uint64_t> cloud_versions;               // Write: the versions `clouds` were taken at
    const LocalMap* map = nullptr;                           // Checkpoint
    std::shared_mutex* mutex = nullptr;                      // Checkpoint
    std::vector<CellKey> checkpoint_keys;                    // Checkpoint
    std::set<CellKey> exclude;                               // ReadAll
    std::promise<PointCloud> result;                         // ReadAll
    std::promise<void> done;                                 // Sync
    std::int64_t pending_points = 0;                         // RAM held by the job
  };
  void enqueue(Job job);
  void worker();
  void run(Job& job);
  void queue_reads(const CellRange& range, const LocalMap& map);
  // Cell versions the worker stored (checkpoints, flushes) become the loaded cells' clean versions.
  void merge_stored_versions(const LocalMap& map);
  // RAII: marks that the caller waits for the worker while holding the map exclusively, so that a checkpoint
  // does not wait for the map's lock (it skips the rest of its cells instead).
  struct CallerWaiting;

  MappingConfig config_;
  GridGeometry geometry_;
  std::shared_ptr<CellStorage> storage_;
  MapMode mode_;
  CellWindow window_;
  Stats stats_;
  std::set<CellKey> stored_;                   // caller's view of the storage
  std::set<CellKey> reading_;                  // reads queued, not yet attached
  std::map<CellKey, std::uint64_t> clean_version_;  // version of each loaded cell when last read or written

  mutable std::mutex mutex_;                   // guards the fields below
  std::condition_variable cv_work_, cv_done_;
  std::deque<Job> queue_;
  bool busy_ = false, stop_ = false;
  std::vector<std::unique_ptr<Cell>> loaded_;  // read by the worker, to attach
  std::exception_ptr error_;
  std::int64_t pending_points_ = 0;            // points held by queued write / drop jobs
  std::int64_t cells_written_ = 0;
  std::map<CellKey, std::uint64_t> checkpointed_;  // versions written by checkpoints, flushes (worker → caller)
  std::map<CellKey, std::unique_ptr<Cell>> unwritten_;  // detached cells whose write failed (retried)
  std::set<CellKey> returned_;                 // cells in loaded_ that came from unwritten_ (still dirty)
  std::int64_t write_failures_ = 0;
  std::string last_write_error_;
  std::atomic<bool> caller_waiting_{false};
  std::thread thread_;
};

}  // namespace wiln::mapping

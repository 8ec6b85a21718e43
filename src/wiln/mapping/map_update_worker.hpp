#pragma once
// Runs a teach's map jobs (Mapper::update for registered scans, Mapper::localize for sweeps that do not enter the
// map, checkpoints) in their order on a worker thread, so that the next sweep's registration runs while the map
// absorbs the previous one (docs/mapping.md, "Map updates off the pose path"). Registration never reads the local
// map itself, only the latest reference snapshot, so nothing waits for the map but the next map job (and, at the
// start, the sweep after the founding scan, until the first snapshot exists).
// norlab_icp_mapper also updates its map in a thread, but holds a lock that blocks localization meanwhile
// (issue 4 lists it as a defect to avoid).
//
// At most one job waits behind the running one: a producer faster than the map blocks in its next call, so every
// scan still enters the map as the update condition decides and nothing is dropped. The map built is the one the
// same calls made synchronously build (test MapUpdateWorker.BuildsTheMapTheSynchronousCallsBuild).
//
// A failing job (a storage error, a non-finite pose) never throws at the caller, who would lose the sweep it is
// handling for a failure of another: take_failure() returns its message once (naming the job's sweep, and how
// many failed after it); the jobs after it still run, as they would have synchronously.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/mapping/mapper.hpp"

namespace wiln::mapping {

class MapUpdateWorker {
 public:
  // What the latest completed jobs left (read by the caller between its own calls).
  struct Status {
    std::int64_t completed = 0;       // jobs completed (any kind)
    std::int64_t updates = 0;         // update() jobs completed
    std::int64_t admitted = 0;        // ... of which the update condition admitted the scan into the map
    MapUpdateStats last_update;       // the latest completed update() job's (wall time: last_update.total_ms)
    std::int64_t map_points = 0;      // local map after the latest completed job
    std::int64_t loaded_cells = 0;
  };

  // `background` false: every call runs its job at once on the calling thread (failures are collected the same).
  MapUpdateWorker(Mapper& mapper, bool background);
  // Waits for the queued jobs (a failure among them not taken by then is dropped with the worker).
  ~MapUpdateWorker();
  MapUpdateWorker(const MapUpdateWorker&) = delete;
  MapUpdateWorker& operator=(const MapUpdateWorker&) = delete;

  // Each queues its job, blocking while one already waits.
  void update(PointCloud scan, const Isometry3& T_map_sensor, std::optional<double> overlap);
  void localize(const Isometry3& T_map_sensor, double stamp);
  void checkpoint();
  // Waits until every queued job is done (the mapper is then the caller's until its next call here).
  void drain();
  Status status() const;
  // The first failed job's message since the last call, with the count of those that failed after it; once.
  std::optional<std::string> take_failure();

 private:
  struct Job {
    std::function<void(Status&)> run;
    std::string what;  // "map update of the sweep at t = …" (error messages)
  };
  void submit(Job job);
  void sample_map(Status& status) const;  // map_points, loaded_cells
  void run_job(Job& job, Status& status) const;
  void execute(Job& job);
  void worker();

  Mapper& mapper_;
  bool background_;
  mutable std::mutex mutex_;
  std::condition_variable cv_work_, cv_room_;
  std::deque<Job> queue_;  // not yet started
  bool running_ = false, stop_ = false;
  Status status_;
  std::optional<std::string> failure_;  // the first failed job's message, until reported
  std::int64_t later_failures_ = 0;
  std::thread thread_;
};

}  // namespace wiln::mapping

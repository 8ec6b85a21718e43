#include "wiln/mapping/voxel_manager.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "wiln/core/error.hpp"

namespace wiln::mapping {

namespace {
// Points that queued unloads may hold before move_to() waits for the writer (bounds RAM if the disk is slow).
constexpr std::int64_t kMaxPendingPoints = 4'000'000;

double distance2(const CellKey& k, const Eigen::Vector3d& p, double v) {
  const Eigen::Vector3d c((k.i + 0.5) * v, (k.j + 0.5) * v, (k.k + 0.5) * v);
  return (c - p).squaredNorm();
}
}  // namespace

struct VoxelManager::CallerWaiting {
  std::atomic<bool>& flag;
  explicit CallerWaiting(std::atomic<bool>& f) : flag(f) { flag = true; }
  ~CallerWaiting() { flag = false; }
};

VoxelManager::Stats VoxelManager::stats() const {
  Stats s = stats_;
  std::lock_guard lock(mutex_);
  s.cells_written = cells_written_;
  s.write_failures = write_failures_;
  s.cells_unwritten = static_cast<std::int64_t>(unwritten_.size());
  return s;
}

VoxelManager::VoxelManager(const MappingConfig& config, std::shared_ptr<CellStorage> storage, MapMode mode)
    : config_(config),
      geometry_(GridGeometry::make(config.cell_size, config.min_distance_new_point)),
      storage_(std::move(storage)),
      mode_(mode),
      window_(config.cell_size, config.sensor_range, config.buffer_cells, config.rewindow_cells) {
  if (!storage_) throw Error("voxel manager: no cell storage");
  if (mode_ == MapMode::Teach && !storage_->writable())
    throw Error("voxel manager: teach writes cells, but " + storage_->describe() + " is read-only");
  for (const CellKey& k : storage_->keys()) stored_.insert(k);
  thread_ = std::thread([this] { worker(); });
}

VoxelManager::~VoxelManager() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_work_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void VoxelManager::rethrow_if_failed() {
  std::exception_ptr e;
  {
    std::lock_guard lock(mutex_);
    e = error_;
  }
  if (!e) return;
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& ex) {
    throw Error("voxel manager (" + storage_->describe() + "): " + ex.what());
  } catch (...) {
    throw Error("voxel manager (" + storage_->describe() + "): unknown error in the worker thread");
  }
}

void VoxelManager::enqueue(Job job) {
  {
    std::lock_guard lock(mutex_);
    pending_points_ += job.pending_points;
    queue_.push_back(std::move(job));
  }
  cv_work_.notify_one();
}

bool VoxelManager::loading() const {
  std::lock_guard lock(mutex_);
  return !reading_.empty() || !loaded_.empty();
}

void VoxelManager::wait_idle() {
  CallerWaiting waiting(caller_waiting_);
  std::unique_lock lock(mutex_);
  cv_done_.wait(lock, [&] { return queue_.empty() && !busy_; });
}

void VoxelManager::worker() {
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      cv_work_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stop_ and nothing left: queued writes always complete first
      job = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    try {
      run(job);
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      if (job.kind == Job::Kind::Write) {
        // Nothing is lost: the detached cells wait in memory for the next write (flush's serialized cells are
        // still in the map, and not marked clean).
        ++write_failures_;
        last_write_error_ = e.what();
        for (auto& c : job.cells) unwritten_[c->key] = std::move(c);
      } else if (!error_) {
        error_ = std::current_exception();
      }
      if (job.kind == Job::Kind::ReadAll) {
        try {
          job.result.set_exception(std::current_exception());
        } catch (...) {
        }
      }
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (!error_) error_ = std::current_exception();
      if (job.kind == Job::Kind::ReadAll) {
        try {
          job.result.set_exception(std::current_exception());
        } catch (...) {
        }
      }
    }
    {
      std::lock_guard lock(mutex_);
      busy_ = false;
      pending_points_ -= job.pending_points;
    }
    cv_done_.notify_all();
  }
}

void VoxelManager::run(Job& job) {
  using K = Job::Kind;
  switch (job.kind) {
    case K::Read: {
      const float prior = static_cast<float>(config_.dynamic_filter.prior);
      const float unknown_r = static_cast<float>(config_.surface_normals.max_distance);
      for (const CellKey& key : job.keys) {
        {
          // A cell whose write failed is newer than what the storage holds: it comes back as it is.
          std::lock_guard lock(mutex_);
          if (auto it = unwritten_.find(key); it != unwritten_.end()) {
            returned_.insert(key);
            loaded_.push_back(std::move(it->second));
            unwritten_.erase(it);
            continue;
          }
        }
        std::optional<PointCloud> cloud = storage_->read(key);
        std::unique_ptr<Cell> cell;
        if (cloud) {
          cell = LocalMap::cell_from_cloud(geometry_, key, *cloud, prior, unknown_r);
        } else {  // erased meanwhile: an empty cell keeps the bookkeeping simple
          cell = std::make_unique<Cell>();
          cell->key = key;
          const int m = geometry_.blocks_per_cell;
          cell->blocks.resize(static_cast<std::size_t>(m * m * m));
        }
        {
          std::lock_guard lock(mutex_);
          loaded_.push_back(std::move(cell));
        }
        cv_done_.notify_all();
      }
      break;
    }
    case K::Write: {
      std::vector<PointCloud> own;
      own.reserve(job.cells.size());
      for (const auto& c : job.cells) own.push_back(LocalMap::to_cloud(*c));
      std::vector<std::pair<CellKey, const PointCloud*>> batch;
      for (std::size_t i = 0; i < job.cells.size(); ++i) batch.emplace_back(job.cells[i]->key, &own[i]);
      for (const auto& [k, c] : job.clouds) batch.emplace_back(k, &c);
      if (!batch.empty()) storage_->write(batch);
      std::lock_guard lock(mutex_);
      cells_written_ += static_cast<std::int64_t>(batch.size());
      for (std::size_t i = 0; i < job.clouds.size() && i < job.cloud_versions.size(); ++i)
        checkpointed_[job.clouds[i].first] = job.cloud_versions[i];
      break;
    }
    case K::Drop:
      job.cells.clear();
      break;
    case K::Sync:
      job.done.set_value();
      break;
    case K::Checkpoint: {
      std::vector<std::pair<CellKey, PointCloud>> clouds;
      std::vector<std::uint64_t> versions;
      for (const CellKey& key : job.checkpoint_keys) {
        // One cell at a time under a shared lock: the mapper waits at most one cell's serialization. Never
        // block on the lock while the mapper, holding it, waits for this thread (that would deadlock): the
        // cells left are then simply written by the next checkpoint or flush.
        std::shared_lock lock(*job.mutex, std::defer_lock);
        while (!lock.try_lock()) {
          if (caller_waiting_) break;
          std::this_thread::sleep_for(std::chrono::microseconds(500));
        }
        if (!lock.owns_lock()) break;
        const Cell* c = job.map->peek_cell(key);
        if (!c) continue;  // unloaded meanwhile (and written by the unload)
        clouds.emplace_back(key, LocalMap::to_cloud(*c));
        versions.push_back(c->version);
      }
      std::vector<std::pair<CellKey, const PointCloud*>> batch;
      for (const auto& [k, c] : clouds) batch.emplace_back(k, &c);
      if (!batch.empty()) storage_->write(batch);
      std::lock_guard lock(mutex_);
      cells_written_ += static_cast<std::int64_t>(batch.size());
      for (std::size_t i = 0; i < clouds.size(); ++i) checkpointed_[clouds[i].first] = versions[i];
      break;
    }
    case K::ReadAll: {
      PointCloud all;
      for (const CellKey& key : job.keys) {
        if (job.exclude.count(key)) continue;
        std::optional<PointCloud> c = storage_->read(key);
        if (!c || c->empty()) continue;
        if (all.empty() && all.descriptors().empty())
          all = std::move(*c);
        else
          all.append(*c);
      }
      job.result.set_value(std::move(all));
      break;
    }
  }
}

int VoxelManager::attach_loaded(LocalMap& map) {
  std::vector<std::unique_ptr<Cell>> ready;
  std::set<CellKey> returned;
  {
    std::lock_guard lock(mutex_);
    ready.swap(loaded_);
    returned.swap(returned_);
    // A version stored for an earlier load of these cells (a checkpoint finishing after their unload) says
    // nothing about this load: versions restart at each load.
    for (const auto& c : ready) checkpointed_.erase(c->key);
  }
  int attached = 0;
  const CellRange r = window_.range();
  for (auto& c : ready) {
    const CellKey key = c->key;
    const bool was_unwritten = returned.count(key) > 0;
    reading_.erase(key);
    if (!window_.initialized() || !r.contains(key)) {  // left the window before it arrived
      if (was_unwritten) {
        std::lock_guard lock(mutex_);
        unwritten_[key] = std::move(c);  // still to be written
      }
      continue;
    }
    if (map.has_cell(key))
      throw Error("voxel manager: internal error: stored cell read while points were added to it in RAM");
    stats_.cells_loaded += 1;
    stats_.points_loaded += c->points();
    if (was_unwritten)
      clean_version_.erase(key);  // not stored yet: written at its next unload or flush
    else
      clean_version_[key] = c->version;
    map.attach(std::move(c));
    ++attached;
  }
  return attached;
}

void VoxelManager::queue_reads(const CellRange& r, const LocalMap& map) {
  std::vector<CellKey> keys;
  for (const CellKey& k : stored_)
    if (r.contains(k) && !map.has_cell(k) && !reading_.count(k)) keys.push_back(k);
  if (keys.empty()) return;
  // Nearest first: the cells the sensor reaches soonest.
  const Eigen::Vector3d centre(0.5 * (r.lo[0] + r.hi[0] + 1) * config_.cell_size,
                               0.5 * (r.lo[1] + r.hi[1] + 1) * config_.cell_size,
                               0.5 * (r.lo[2] + r.hi[2] + 1) * config_.cell_size);
  std::sort(keys.begin(), keys.end(), [&](const CellKey& a, const CellKey& b) {
    return distance2(a, centre, config_.cell_size) < distance2(b, centre, config_.cell_size);
  });
  for (const CellKey& k : keys) reading_.insert(k);
  Job job;
  job.kind = Job::Kind::Read;
  job.keys = std::move(keys);
  enqueue(std::move(job));
}

void VoxelManager::merge_stored_versions(const LocalMap& map) {
  std::lock_guard lock(mutex_);
  for (const auto& [k, v] : checkpointed_) {
    const auto it = clean_version_.find(k);
    if (it != clean_version_.end() || map.has_cell(k)) clean_version_[k] = std::max(clean_version_[k], v);
  }
  checkpointed_.clear();
}

bool VoxelManager::move_to(const Eigen::Vector3d& sensor, LocalMap& map,
                           const std::function<void(const std::vector<CellKey>&)>& before_unload) {
  rethrow_if_failed();
  merge_stored_versions(map);
  attach_loaded(map);
  const bool changed = window_.update(sensor);
  if (!changed) return false;
  ++stats_.rewindows;
  const CellRange r = window_.range();

  if (before_unload) {
    std::vector<CellKey> leaving;
    for (const CellKey& key : map.cell_keys())
      if (!r.contains(key)) leaving.push_back(key);
    if (!leaving.empty()) before_unload(leaving);
  }
  Job write, drop;
  write.kind = Job::Kind::Write;
  drop.kind = Job::Kind::Drop;
  for (const CellKey& key : map.cell_keys()) {
    if (r.contains(key)) continue;
    std::unique_ptr<Cell> c = map.detach(key);
    const std::int64_t n = c->points();
    stats_.cells_unloaded += 1;
    stats_.points_unloaded += n;
    const auto it = clean_version_.find(key);
    const bool changed_since_stored = it == clean_version_.end() || it->second != c->version;
    if (it != clean_version_.end()) clean_version_.erase(it);
    if (mode_ == MapMode::Teach && changed_since_stored) {
      if (n > 0)
        stored_.insert(key);
      else
        stored_.erase(key);
      write.pending_points += n;
      write.cells.push_back(std::move(c));
    } else {
      drop.pending_points += n;
      drop.cells.push_back(std::move(c));
    }
  }
  {
    // Cells an earlier write failed to store, now outside the window: try again (those inside come back
    // through the reads queued below).
    std::lock_guard lock(mutex_);
    for (auto it = unwritten_.begin(); it != unwritten_.end();) {
      if (r.contains(it->first)) {
        ++it;
        continue;
      }
      write.pending_points += it->second->points();
      write.cells.push_back(std::move(it->second));
      it = unwritten_.erase(it);
    }
  }
  if (!write.cells.empty()) enqueue(std::move(write));
  if (!drop.cells.empty()) enqueue(std::move(drop));
  queue_reads(r, map);

  CallerWaiting waiting(caller_waiting_);
  std::unique_lock lock(mutex_);
  if (pending_points_ > kMaxPendingPoints) {
    ++stats_.backpressure_waits;
    cv_done_.wait(lock, [&] { return pending_points_ <= kMaxPendingPoints / 2 || error_; });
  }
  return true;
}

void VoxelManager::ensure_loaded(const Eigen::AlignedBox3d& box, LocalMap& map) {
  rethrow_if_failed();
  attach_loaded(map);
  const double v = config_.cell_size;
  const int i0 = static_cast<int>(std::floor(box.min().x() / v)), i1 = static_cast<int>(std::floor(box.max().x() / v));
  const int j0 = static_cast<int>(std::floor(box.min().y() / v)), j1 = static_cast<int>(std::floor(box.max().y() / v));
  const int k0 = static_cast<int>(std::floor(box.min().z() / v)), k1 = static_cast<int>(std::floor(box.max().z() / v));
  std::vector<CellKey> missing;
  const CellKey first{i0, std::numeric_limits<int>::min(), std::numeric_limits<int>::min()};
  for (auto it = stored_.lower_bound(first); it != stored_.end() && it->i <= i1; ++it)
    if (it->j >= j0 && it->j <= j1 && it->k >= k0 && it->k <= k1 && !map.has_cell(*it)) missing.push_back(*it);
  if (missing.empty()) return;
  const CellRange r = window_.range();
  std::vector<CellKey> to_read;
  for (const CellKey& k : missing)
    if (!reading_.count(k)) {
      if (!r.contains(k)) continue;  // outside the window: attach would refuse it; nothing inserted there
      to_read.push_back(k);
      reading_.insert(k);
    }
  if (!to_read.empty()) {
    Job job;
    job.kind = Job::Kind::Read;
    job.keys = to_read;
    enqueue(std::move(job));
  }
  const auto t0 = std::chrono::steady_clock::now();
  bool waited = false;
  CallerWaiting waiting(caller_waiting_);
  for (;;) {
    attach_loaded(map);
    bool all = true;
    for (const CellKey& k : missing)
      if (r.contains(k) && !map.has_cell(k)) all = false;
    if (all) break;
    waited = true;
    std::unique_lock lock(mutex_);
    cv_done_.wait(lock, [&] { return !loaded_.empty() || error_ || (queue_.empty() && !busy_); });
    if (error_) {
      lock.unlock();
      rethrow_if_failed();
    }
  }
  if (waited) {
    ++stats_.load_waits;
    stats_.load_wait_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
}

void VoxelManager::flush(const LocalMap& map) {
  rethrow_if_failed();
  if (mode_ != MapMode::Teach) throw Error("voxel manager: flush() writes cells; the map was opened read-only (repeat)");
  Job write;
  write.kind = Job::Kind::Write;
  std::vector<const Cell*> changed;
  map.for_each_cell([&](const Cell& c) {
    const auto it = clean_version_.find(c.key);
    if (it != clean_version_.end() && it->second == c.version) return;
    changed.push_back(&c);
  });
  std::sort(changed.begin(), changed.end(), [](const Cell* a, const Cell* b) { return a->key < b->key; });
  for (const Cell* c : changed) {
    write.clouds.emplace_back(c->key, LocalMap::to_cloud(*c));
    write.cloud_versions.push_back(c->version);  // clean once stored (merge_stored_versions), not before
    if (write.clouds.back().second.empty())
      stored_.erase(c->key);
    else
      stored_.insert(c->key);
  }
  std::int64_t failures_before = 0;
  {
    std::lock_guard lock(mutex_);
    failures_before = write_failures_;
    for (auto& [k, c] : unwritten_) {
      write.pending_points += c->points();
      write.cells.push_back(std::move(c));
    }
    unwritten_.clear();
  }
  if (!write.clouds.empty() || !write.cells.empty()) enqueue(std::move(write));
  wait_idle();
  merge_stored_versions(map);
  rethrow_if_failed();
  std::lock_guard lock(mutex_);
  if (write_failures_ > failures_before)
    throw Error("voxel manager (" + storage_->describe() + "): writing the map's cells failed: " + last_write_error_ +
                " (" + std::to_string(unwritten_.size()) +
                " unloaded cells are kept in memory and the loaded ones stay unsaved; a later flush writes them)");
}

void VoxelManager::checkpoint(const LocalMap& map, std::shared_mutex& mutex) {
  rethrow_if_failed();
  if (mode_ != MapMode::Teach) return;
  Job job;
  job.kind = Job::Kind::Checkpoint;
  job.map = &map;
  job.mutex = &mutex;
  map.for_each_cell([&](const Cell& c) {
    const auto it = clean_version_.find(c.key);
    if (it == clean_version_.end() || it->second != c.version) {
      job.checkpoint_keys.push_back(c.key);
      if (c.points() > 0)
        stored_.insert(c.key);
      else
        stored_.erase(c.key);
    }
  });
  if (!job.checkpoint_keys.empty()) enqueue(std::move(job));
}

PointCloud VoxelManager::read_stored(const std::set<CellKey>& exclude) {
  rethrow_if_failed();
  Job job;
  job.kind = Job::Kind::ReadAll;
  job.keys.assign(stored_.begin(), stored_.end());
  job.exclude = exclude;
  std::future<PointCloud> f = job.result.get_future();
  enqueue(std::move(job));
  try {
    return f.get();
  } catch (const std::exception& e) {
    throw Error("voxel manager (" + storage_->describe() + "): reading the stored cells: " + e.what());
  }
}

}  // namespace wiln::mapping

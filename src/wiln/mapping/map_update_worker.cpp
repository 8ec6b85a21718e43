#include "wiln/mapping/map_update_worker.hpp"

#include <cstdio>
#include <string>
#include <memory>
#include <utility>

#include "wiln/core/error.hpp"

namespace wiln::mapping {

MapUpdateWorker::MapUpdateWorker(Mapper& mapper, bool background) : mapper_(mapper), background_(background) {
  if (background_) thread_ = std::thread([this] { worker(); });
}

MapUpdateWorker::~MapUpdateWorker() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_work_.notify_all();
  thread_.join();
}

void MapUpdateWorker::update(PointCloud scan, const Isometry3& T_map_sensor, std::optional<double> overlap) {
  char what[96];
  std::snprintf(what, sizeof what, "map update of the sweep at t = %.3f s", scan.stamp);
  // std::function needs a copyable callable: the scan is shared, not copied.
  auto s = std::make_shared<const PointCloud>(std::move(scan));
  submit({[this, s, T_map_sensor, overlap](Status& st) {
            st.last_update = mapper_.update(*s, T_map_sensor, overlap);
            ++st.updates;
            if (st.last_update.updated) ++st.admitted;
          },
          what});
}

void MapUpdateWorker::localize(const Isometry3& T_map_sensor, double stamp) {
  char what[96];
  std::snprintf(what, sizeof what, "voxel manager at the sweep at t = %.3f s", stamp);
  submit({[this, T_map_sensor](Status&) { mapper_.localize(T_map_sensor); }, what});
}

void MapUpdateWorker::checkpoint() {
  submit({[this](Status&) { mapper_.checkpoint(); }, "map checkpoint"});
}

void MapUpdateWorker::run_job(Job& job, Status& st) const {
  job.run(st);
  st.map_points = mapper_.local_points();
  st.loaded_cells = static_cast<std::int64_t>(mapper_.loaded_cells());
}

void MapUpdateWorker::submit(Job job) {
  if (!background_) {
    Status st = status_;
    ++st.completed;
    try {
      run_job(job, st);
    } catch (...) {
      ++status_.completed;  // a job that throws counts as done, as in the background
      throw;
    }
    status_ = st;
    return;
  }
  std::unique_lock lock(mutex_);
  cv_room_.wait(lock, [&] { return queue_.empty(); });
  queue_.push_back(std::move(job));
  cv_work_.notify_one();
  // Queued first, thrown after: the jobs after a failure run, as the same calls made synchronously would.
  rethrow_pending();
}

void MapUpdateWorker::drain() {
  if (!background_) return;
  std::unique_lock lock(mutex_);
  cv_room_.wait(lock, [&] { return queue_.empty() && !running_; });
  rethrow_pending();
}

MapUpdateWorker::Status MapUpdateWorker::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

void MapUpdateWorker::rethrow_pending() {
  if (!failure_) return;
  std::string message = std::move(*failure_);
  failure_.reset();
  if (later_failures_ > 0)
    message += " (and " + std::to_string(later_failures_) + " later map job" + (later_failures_ > 1 ? "s" : "") +
               " failed)";
  later_failures_ = 0;
  throw Error(message);
}

void MapUpdateWorker::worker() {
  for (;;) {
    Job job;
    Status st;
    {
      std::unique_lock lock(mutex_);
      cv_work_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and nothing left to do
      job = std::move(queue_.front());
      queue_.pop_front();
      running_ = true;
      st = status_;
    }
    cv_room_.notify_all();
    std::optional<std::string> failure;
    try {
      run_job(job, st);
    } catch (const std::exception& e) {
      failure = job.what + ": " + e.what();
    } catch (...) {
      failure = job.what + ": unknown failure";
    }
    {
      std::lock_guard lock(mutex_);
      if (failure) {
        ++status_.completed;
        if (!failure_)
          failure_ = std::move(failure);
        else
          ++later_failures_;  // reported as a count: most likely it follows from the first
      } else {
        ++st.completed;
        status_ = st;
      }
      running_ = false;
    }
    cv_room_.notify_all();
  }
}

}  // namespace wiln::mapping

#include "wiln/mapping/map_update_worker.hpp"

#include <cstdio>
#include <memory>
#include <string>
#include <utility>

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

void MapUpdateWorker::sample_map(Status& st) const {
  st.map_points = mapper_.local_points();
  st.loaded_cells = static_cast<std::int64_t>(mapper_.loaded_cells());
}

void MapUpdateWorker::run_job(Job& job, Status& st) const {
  job.run(st);
  sample_map(st);
}

// Runs one job (on whichever thread): the status it leaves, or the failure, recorded under the lock.
void MapUpdateWorker::execute(Job& job) {
  Status st;
  {
    std::lock_guard lock(mutex_);
    st = status_;
  }
  bool failed = false;
  std::string message;
  try {
    run_job(job, st);
  } catch (const std::exception& e) {
    failed = true;
    try {
      message = job.what + ": " + e.what();
    } catch (...) {  // no memory for the message: the count still says it
    }
  } catch (...) {
    failed = true;
    try {
      message = job.what + ": unknown failure";
    } catch (...) {
    }
  }
  std::lock_guard lock(mutex_);
  if (failed) {
    try {  // what the map holds now (a failed update may have changed part of it)
      sample_map(st);
    } catch (...) {
    }
    if (!failure_ && !message.empty())
      failure_ = std::move(message);
    else
      ++later_failures_;  // reported as a count: most likely it follows from the first (or had no message)
  }
  ++st.completed;
  status_ = st;
}

void MapUpdateWorker::submit(Job job) {
  if (!background_) {
    execute(job);
    return;
  }
  std::unique_lock lock(mutex_);
  cv_room_.wait(lock, [&] { return queue_.empty(); });
  queue_.push_back(std::move(job));
  cv_work_.notify_one();
}

void MapUpdateWorker::drain() {
  if (!background_) return;
  std::unique_lock lock(mutex_);
  cv_room_.wait(lock, [&] { return queue_.empty() && !running_; });
}

MapUpdateWorker::Status MapUpdateWorker::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

std::optional<std::string> MapUpdateWorker::take_failure() {
  std::lock_guard lock(mutex_);
  if (!failure_ && later_failures_ == 0) return std::nullopt;
  if (!failure_) {  // none could be named (no memory for a message)
    const std::int64_t n = std::exchange(later_failures_, 0);
    return std::to_string(n) + " map job" + (n > 1 ? "s" : "") + " failed (no memory left for a message)";
  }
  std::string message = std::move(*failure_);
  if (later_failures_ > 0)
    message += " (and " + std::to_string(later_failures_) + " later map job" + (later_failures_ > 1 ? "s" : "") +
               " failed)";
  failure_.reset();
  later_failures_ = 0;
  return message;
}

void MapUpdateWorker::worker() {
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      cv_work_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and nothing left to do
      job = std::move(queue_.front());
      queue_.pop_front();
      running_ = true;
    }
    cv_room_.notify_all();
    execute(job);
    {
      std::lock_guard lock(mutex_);
      running_ = false;
    }
    cv_room_.notify_all();
  }
}

}  // namespace wiln::mapping

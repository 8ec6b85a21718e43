#include "wiln/mapping/reference_builder.hpp"

#include <chrono>

#include "wiln/core/error.hpp"

namespace wiln::mapping {

ReferenceBuilder::ReferenceBuilder(Capture capture, registration::ReferenceOptions options, bool background)
    : capture_(std::move(capture)), options_(std::move(options)), background_(background) {
  options_.use_existing_normals = true;  // the map's normals: computed incrementally, oriented per sensor
  if (background_) thread_ = std::thread([this] { worker(); });
}

ReferenceBuilder::~ReferenceBuilder() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_request_.notify_all();
  if (thread_.joinable()) thread_.join();
}

ReferenceSnapshot ReferenceBuilder::build(std::uint64_t version, const Eigen::Vector3d& center) const {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  PointCloud cloud = capture_(center);
  const auto t1 = Clock::now();
  ReferenceSnapshot s;
  s.version = version;
  s.center = center;
  s.points = cloud.size();
  if (!cloud.empty()) s.reference = std::make_shared<const registration::Reference>(std::move(cloud), options_, true);
  s.capture_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  s.build_ms = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
  return s;
}

void ReferenceBuilder::request(std::uint64_t version, const Eigen::Vector3d& center) {
  rethrow_if_failed();
  if (!background_) {
    ReferenceSnapshot s = build(version, center);
    std::lock_guard lock(mutex_);
    requested_ = std::max(requested_, version);
    latest_ = std::move(s);
    ++builds_;
    return;
  }
  {
    std::lock_guard lock(mutex_);
    requested_ = std::max(requested_, version);
    pending_ = std::make_pair(version, center);
  }
  cv_request_.notify_one();
}

void ReferenceBuilder::worker() {
  for (;;) {
    std::pair<std::uint64_t, Eigen::Vector3d> job;
    {
      std::unique_lock lock(mutex_);
      cv_request_.wait(lock, [&] { return stop_ || pending_.has_value(); });
      if (stop_) return;
      job = *pending_;
      pending_.reset();
      building_ = true;
    }
    try {
      ReferenceSnapshot s = build(job.first, job.second);
      std::lock_guard lock(mutex_);
      if (s.version >= latest_.version) latest_ = std::move(s);
      ++builds_;
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    {
      std::lock_guard lock(mutex_);
      building_ = false;
    }
    cv_done_.notify_all();
  }
}

ReferenceSnapshot ReferenceBuilder::latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

ReferenceSnapshot ReferenceBuilder::wait_for(std::uint64_t version) {
  std::unique_lock lock(mutex_);
  if (version > requested_) throw Error("reference builder: waiting for a snapshot that was never requested");
  cv_done_.wait(lock, [&] { return latest_.version >= version || error_ || (!pending_ && !building_ && !background_); });
  if (error_) {
    lock.unlock();
    rethrow_if_failed();
  }
  return latest_;
}

std::uint64_t ReferenceBuilder::requested_version() const {
  std::lock_guard lock(mutex_);
  return requested_;
}

std::int64_t ReferenceBuilder::builds() const {
  std::lock_guard lock(mutex_);
  return builds_;
}

void ReferenceBuilder::rethrow_if_failed() const {
  std::exception_ptr e;
  {
    std::lock_guard lock(mutex_);
    e = error_;
  }
  if (!e) return;
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& ex) {
    throw Error(std::string("mapping: building the ICP reference failed: ") + ex.what());
  } catch (...) {
    throw Error("mapping: building the ICP reference failed");
  }
}

}  // namespace wiln::mapping

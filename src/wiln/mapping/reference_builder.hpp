#pragma once
// Builds the ICP reference (registration::Reference: mean-centred points, kd-tree, the map's own normals) from
// the local map off the hot path. Building a kd-tree over a forest local map takes hundreds of milliseconds
// (≈ 9 ms per 64 k points), far more than a sweep's budget, so the registration always uses the latest
// *completed* snapshot while the next one is built on a worker thread (docs/mapping.md measures how stale it
// gets and that it does not hurt). Requests coalesce: while one build runs, only the newest request waits.
#include <Eigen/Core>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "wiln/core/point_cloud.hpp"
#include "wiln/registration/reference.hpp"

namespace wiln::mapping {

struct ReferenceSnapshot {
  std::shared_ptr<const registration::Reference> reference;  // null when the map was empty
  std::uint64_t version = 0;       // the map version it was captured from
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // sensor position it was cropped around
  std::int64_t points = 0;
  double capture_ms = 0;           // copying out of the local map (under its shared lock)
  double build_ms = 0;             // kd-tree and normal sanitation (no lock held)
};

class ReferenceBuilder {
 public:
  // Copies the map's points (the builder calls it on its own thread; it takes whatever lock it needs).
  using Capture = std::function<PointCloud(const Eigen::Vector3d& center)>;
  ReferenceBuilder(Capture capture, registration::ReferenceOptions options, bool background);
  ~ReferenceBuilder();
  ReferenceBuilder(const ReferenceBuilder&) = delete;
  ReferenceBuilder& operator=(const ReferenceBuilder&) = delete;

  // Asks for a snapshot of map version `version` around `center` (synchronous when not in background mode).
  void request(std::uint64_t version, const Eigen::Vector3d& center);
  // The latest completed snapshot (never blocks for a build).
  ReferenceSnapshot latest() const;
  // Blocks until a snapshot of at least `version` is complete (after request()ing it). Returns it.
  ReferenceSnapshot wait_for(std::uint64_t version);
  std::uint64_t requested_version() const;
  std::int64_t builds() const;
  // A failure in the worker (out of memory, non-finite map point) is rethrown here as wiln::Error.
  void rethrow_if_failed() const;

 private:
  ReferenceSnapshot build(std::uint64_t version, const Eigen::Vector3d& center) const;
  void worker();

  Capture capture_;
  registration::ReferenceOptions options_;
  bool background_;
  mutable std::mutex mutex_;
  std::condition_variable cv_request_, cv_done_;
  std::optional<std::pair<std::uint64_t, Eigen::Vector3d>> pending_;
  std::uint64_t requested_ = 0;
  bool building_ = false, stop_ = false;
  ReferenceSnapshot latest_;
  std::int64_t builds_ = 0;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace wiln::mapping

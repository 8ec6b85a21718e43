#include "wiln/mapping/mapper.hpp"

#include <chrono>
#include <ctime>
#include <cmath>
#include <mutex>
#include <sstream>

#include "wiln/core/error.hpp"

namespace wiln::mapping {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

registration::ReferenceOptions reference_options(const MappingConfig& c) {
  registration::ReferenceOptions o;
  o.normals.knn = c.surface_normals.knn;
  o.normals.min_planarity_ratio = c.surface_normals.min_planarity_ratio;
  o.use_existing_normals = true;
  return o;
}
}  // namespace

Mapper::Mapper(const MappingConfig& config, std::shared_ptr<CellStorage> storage, MapMode mode)
    : config_(config),
      mode_(mode),
      geometry_(GridGeometry::make(config.cell_size, config.min_distance_new_point)),
      map_(geometry_),
      voxels_(config, std::move(storage), mode),
      dynamic_(config.dynamic_filter, config.sensor_range, config.min_distance_new_point,
               config.surface_normals.max_distance) {
  builder_ = std::make_unique<ReferenceBuilder>(
      [this](const Eigen::Vector3d& centre) {
        std::shared_lock lock(mutex_);
        return map_.reference_cloud(centre, config_.reference.radius);
      },
      reference_options(config_), config_.reference.background);
}

Mapper::~Mapper() {
  // An unfinished teach keeps what it mapped: write the loaded cells (errors cannot be reported from here;
  // call flush() to see them). The builder stops before the map goes away (member order).
  builder_.reset();
  if (mode_ == MapMode::Teach && started_) {
    try {
      flush();
    } catch (...) {
    }
  }
}

void Mapper::check_pose(const Isometry3& T) const {
  if (!T.matrix().allFinite()) throw Error("mapping: the sensor pose T_map_sensor is not finite");
  const double err = (T.linear() * T.linear().transpose() - Eigen::Matrix3d::Identity()).norm();
  if (err > 1e-3) {
    std::ostringstream os;
    os << "mapping: the rotation of T_map_sensor is not orthonormal (‖RRᵀ − I‖ = " << err << ")";
    throw Error(os.str());
  }
  if (T.translation().cwiseAbs().maxCoeff() > kMaxCoordinate)
    throw Error("mapping: the sensor pose is beyond the supported extent");
}

std::shared_ptr<const registration::Reference> Mapper::reference() const {
  builder_->rethrow_if_failed();
  return builder_->latest().reference;
}

std::shared_ptr<const registration::Reference> Mapper::reference(std::uint64_t max_age) {
  const std::uint64_t target = version_ > max_age ? version_ - max_age : 0;
  if (builder_->requested_version() < target || requested_ == 0) request_reference(requested_center_);
  return builder_->wait_for(target).reference;
}

ReferenceSnapshot Mapper::reference_snapshot() const { return builder_->latest(); }

void Mapper::request_reference(const Eigen::Vector3d& center) {
  requested_ = version_;
  requested_center_ = center;
  sweeps_since_request_ = 0;
  builder_->request(version_, center);
}

void Mapper::maybe_request_reference(const Eigen::Vector3d& sensor, bool cells_changed) {
  // One rule for every sweep, whatever the update condition: a new snapshot is asked for when there is none,
  // when cells were loaded or unloaded (the snapshot would lack or keep whole cells), when a cropped snapshot's
  // centre is rebuild_distance behind, or when the map changed and rebuild_every sweeps passed since the last
  // request (teach: insertions and removals reach the ICP at most rebuild_every sweeps late).
  ++sweeps_since_request_;
  if (version_ == 0) return;  // nothing mapped or loaded yet
  const bool none = requested_ == 0;
  const bool moved = config_.reference.radius > 0 &&
                     (sensor - requested_center_).norm() > config_.reference.rebuild_distance;
  const bool stale = requested_ < version_ &&
                     sweeps_since_request_ >= static_cast<std::uint64_t>(config_.reference.rebuild_every);
  if (none || cells_changed || moved || stale) request_reference(sensor);
}

void Mapper::follow(const Eigen::Vector3d& sensor, MapUpdateStats* st) {
  const auto before = voxels_.stats();
  // Teach: a cell leaves RAM with its normals complete (recompute_delay), while its neighbours are still loaded.
  const auto complete_leaving = [&](const std::vector<CellKey>& keys) { complete_normals(&keys); };
  const bool rewindowed = mode_ == MapMode::Teach ? voxels_.move_to(sensor, map_, complete_leaving)
                                                  : voxels_.move_to(sensor, map_);
  const auto after = voxels_.stats();
  if (after.cells_loaded != before.cells_loaded || after.cells_unloaded != before.cells_unloaded) ++version_;
  if (st) {
    st->rewindowed = rewindowed;
    st->loaded_cells = static_cast<std::int64_t>(map_.cell_count());
  }
}

void Mapper::initial_load(const Eigen::Vector3d& sensor) {
  voxels_.move_to(sensor, map_);
  voxels_.wait_idle();
  voxels_.attach_loaded(map_);
  voxels_.rethrow_if_failed();
  ++version_;
  started_ = true;
}

bool Mapper::should_update(const Isometry3& T, double stamp, std::optional<double> overlap) const {
  if (!have_update_) return true;
  switch (config_.update_condition) {
    case UpdateCondition::EveryScan:
      return true;
    case UpdateCondition::Distance:
      return (T.translation() - last_update_position_).norm() > config_.update_value;
    case UpdateCondition::Delay:
      if (!(stamp > 0) || !std::isfinite(stamp))
        throw Error("mapping: update condition 'delay' needs scan stamps (PointCloud::stamp is " +
                    std::to_string(stamp) + ")");
      return stamp - last_update_stamp_ > config_.update_value;
    case UpdateCondition::Overlap:
      if (!overlap || !std::isfinite(*overlap))
        throw Error("mapping: update condition 'overlap' needs the registration's overlap for every scan");
      return *overlap < config_.update_value;
  }
  return true;
}

MapUpdateStats Mapper::update(const PointCloud& scan, const Isometry3& T, std::optional<double> overlap) {
  if (mode_ != MapMode::Teach) throw Error("mapping: update() in repeat: the map is not updated during a repeat (§3.4)");
  check_pose(T);
  builder_->rethrow_if_failed();
  const auto t0 = Clock::now();
  const double c0 = thread_cpu_ms();
  MapUpdateStats st;
  const Eigen::Vector3d sensor = T.translation();
  bool changed = false;
  {
    std::unique_lock lock(mutex_);
    const std::uint64_t v0 = version_;
    if (!started_) initial_load(sensor);
    follow(sensor, &st);
    st.voxel_ms = thread_cpu_ms() - c0;
    changed = version_ != v0;
    if (!should_update(T, scan.stamp, overlap)) {
      st.map_points = map_.size();
      lock.unlock();
      maybe_request_reference(sensor, changed);
      st.total_ms = ms_since(t0);
      st.cpu_ms = thread_cpu_ms() - c0;
      return st;
    }
    st.updated = true;
    ++updates_;

    // Input filters (robot body) and the sensor range r, in the sensor frame.
    PointCloud filtered(scan.points());
    filtered.drop_invalid(true);
    registration::apply_filters(config_.input_filters, filtered);
    const float r = static_cast<float>(config_.sensor_range);
    Eigen::Matrix3Xf S(3, filtered.size());
    Eigen::Index n = 0;
    for (Eigen::Index i = 0; i < filtered.size(); ++i) {
      const auto q = filtered.point(i);
      const float d2 = q.squaredNorm();
      if (d2 > r * r || !(d2 > 0)) continue;
      S.col(n++) = q;
    }
    S.conservativeResize(3, n);
    st.scan_points = n;
    {
      const double tv = thread_cpu_ms();
      voxels_.ensure_loaded(Eigen::AlignedBox3d(sensor.array() - r, sensor.array() + r), map_);
      st.voxel_ms += thread_cpu_ms() - tv;
    }

    // Dynamic-point filter on the map as it was, then insertion into the cleaned map.
    changed_.clear();
    const double td = thread_cpu_ms();
    if (config_.dynamic_filter.enabled && map_.size() > 0) {
      st.dynamic = dynamic_.apply(map_, S, T, changed_);
      st.removed = st.dynamic.points_removed;
      map_.commit();
    }
    st.dynamic_ms = thread_cpu_ms() - td;

    const double ti = thread_cpu_ms();
    const Eigen::Matrix3f R = T.linear().cast<float>();
    const Eigen::Vector3f t = sensor.cast<float>();
    const float rho = static_cast<float>(config_.min_distance_new_point);
    const float prior = static_cast<float>(config_.dynamic_filter.prior);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3f x = R * S.col(i) + t;
      if (map_.any_within(x, rho)) continue;
      MapPoint mp;
      mp.position = x;
      const Eigen::Vector3f to_sensor = t - x;
      const float len = to_sensor.norm();
      mp.observation = len > 0 ? Eigen::Vector3f(to_sensor / len) : Eigen::Vector3f::UnitZ();
      mp.normal = mp.observation;
      mp.probability_dynamic = prior;
      mp.flags = MapPoint::kNew;
      Block& b = map_.append(mp);
      b.normals_due = std::min(b.normals_due, updates_);
      changed_.push_back(x);
      ++st.inserted;
    }
    map_.commit();
    st.insert_ms = thread_cpu_ms() - ti;

    const double tn = thread_cpu_ms();
    const Due due{updates_, config_.surface_normals.recompute_delay};
    st.dirty = mark_changed_neighbourhoods(map_, changed_, config_.surface_normals, due);
    const NormalStats ns = update_normals(map_, pending_blocks(map_, updates_), config_.surface_normals,
                                          static_cast<float>(config_.min_distance_new_point), due);
    if (due.delay > 0) st.normals_waiting = normals_waiting(map_);  // none can wait at delay 0
    st.normals = ns.computed;
    st.degenerate = ns.degenerate;
    st.normal_searches = ns.single_searches;
    st.normals_ms = thread_cpu_ms() - tn;

    ++version_;
    have_update_ = true;
    last_update_position_ = sensor;
    last_update_stamp_ = scan.stamp;
    st.map_points = map_.size();
    st.loaded_cells = static_cast<std::int64_t>(map_.cell_count());
  }
  maybe_request_reference(sensor, changed);
  st.total_ms = ms_since(t0);
  st.cpu_ms = thread_cpu_ms() - c0;
  return st;
}

void Mapper::localize(const Isometry3& T) {
  check_pose(T);
  builder_->rethrow_if_failed();
  const Eigen::Vector3d sensor = T.translation();
  bool first = false, changed = false;
  {
    std::unique_lock lock(mutex_);
    const std::uint64_t v0 = version_;
    if (!started_) {
      initial_load(sensor);
      first = true;
    }
    follow(sensor, nullptr);
    changed = version_ != v0;
  }
  maybe_request_reference(sensor, changed);
  if (first) builder_->wait_for(version_);
}

void Mapper::complete_normals(const std::vector<CellKey>* cells) {
  std::vector<Block*> blocks;
  if (!cells) {
    blocks = pending_blocks(map_, Block::kNoNormalDue - 1);
  } else {
    for (const CellKey& key : *cells)
      if (Cell* c = map_.find_cell(key))
        for (const std::uint32_t bi : c->occupied)
          if (Block* b = c->blocks[bi].get(); b->normals_pending()) blocks.push_back(b);
  }
  if (!blocks.empty())
    update_normals(map_, blocks, config_.surface_normals, static_cast<float>(config_.min_distance_new_point),
                   Due{updates_, 0});
}

void Mapper::flush() {
  if (mode_ == MapMode::Teach) {
    std::unique_lock lock(mutex_);
    complete_normals();
  }
  std::shared_lock lock(mutex_);
  voxels_.flush(map_);
}

void Mapper::checkpoint() { voxels_.checkpoint(map_, mutex_); }

void Mapper::sync() {
  voxels_.wait_idle();
  bool changed = false;
  {
    std::unique_lock lock(mutex_);
    if (voxels_.attach_loaded(map_) > 0) {
      ++version_;
      changed = true;
    }
  }
  voxels_.rethrow_if_failed();
  if (changed) maybe_request_reference(requested_center_, true);
}

PointCloud Mapper::local_map_cloud() const {
  std::shared_lock lock(mutex_);
  return map_.to_cloud();
}

PointCloud Mapper::global_map() {
  std::set<CellKey> loaded;
  PointCloud local;
  {
    std::shared_lock lock(mutex_);
    for (const CellKey& k : map_.cell_keys()) loaded.insert(k);
    local = map_.to_cloud();
  }
  PointCloud stored = voxels_.read_stored(loaded);
  if (local.empty()) return stored;
  if (!stored.empty()) local.append(stored);
  return local;
}

std::int64_t Mapper::local_points() const {
  std::shared_lock lock(mutex_);
  return map_.size();
}

std::size_t Mapper::loaded_cells() const {
  std::shared_lock lock(mutex_);
  return map_.cell_count();
}

}  // namespace wiln::mapping

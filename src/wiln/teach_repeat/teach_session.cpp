#include "wiln/teach_repeat/teach_session.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <optional>
#include <string>

#include "wiln/control/reference_path_recorder.hpp"
#include "wiln/core/error.hpp"
#include "wiln/mapping/database_cell_storage.hpp"
#include "wiln/mapping/map_update_worker.hpp"
#include "wiln/mapping/mapper.hpp"
#include "wiln/prior/trajectory_buffer.hpp"

namespace wiln::teach_repeat {

namespace {
double ms_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
// Checkpoint cadence: cells and the path so far reach the database every this many sweeps (10 s at 10 Hz), so
// a teach killed at any moment loses at most that much of its end.
constexpr std::int64_t kCheckpointSweeps = 100;
}  // namespace

struct TeachSession::State {
  PipelineConfig config;
  std::string final_name;  // the map's name when finished
  store::MapDatabase db;
  std::string name;        // the name it is taught under (final_name, or its staging name when replacing one)
  Localizer localizer;
  mapping::Mapper mapper;
  mapping::MapUpdateWorker map_jobs;  // every mapper call but reference() goes through it (after mapper: joins first)
  control::ReferencePathRecorder recorder;
  std::int64_t sweeps = 0, rejected = 0;
  std::int64_t reported_updates = 0;  // map updates whose time a SweepRecord already carries
  // Map jobs that failed during the teach: the first one's message and how many (kept in the map's metadata).
  std::string first_map_failure;
  std::int64_t map_failures = 0;
  bool map_failure_taken = false;
  std::int64_t map_failures_recorded = 0;  // in the metadata

  // Takes the worker's failure, if any, into the teach's account; returns it.
  std::optional<std::string> collect_map_failure() {
    auto f = map_jobs.take_failure();
    if (f) {
      if (map_failures == 0) first_map_failure = *f;
      ++map_failures;  // (one report may stand for several jobs: its message counts them)
    }
    return f;
  }
  // Waits for every map job handed over; takes a failure among them into the account.
  std::optional<std::string> settle_map() {
    map_jobs.drain();
    return collect_map_failure();
  }
  void record_map_failures() {
    if (map_failures == 0 || map_failures_recorded == map_failures) return;
    db.set_metadata(name, "map_update_failures", std::to_string(map_failures));
    db.set_metadata(name, "map_update_failure", first_map_failure);
    map_failures_recorded = map_failures;
  }
  bool finished = false;
  ReferenceTrajectory finished_path;  // what finish() decided, kept in case writing it fails
  // The path is recorded at the prior's rate (100 Hz), not once per sweep (12 cm apart at 1.25 m/s): d_ref =
  // 5 cm needs it. Poses between two sweeps take the map ← odometry correction interpolated between theirs.
  double recorded_until = -std::numeric_limits<double>::infinity();
  Isometry3 previous_correction = Isometry3::Identity();

  void record_until(double t) {
    const Isometry3& correction = localizer.map_from_odometry();
    const auto& poses = localizer.integrator().trajectory().poses();
    const double t0 = recorded_until;
    auto it = std::upper_bound(poses.begin(), poses.end(), t0,
                               [](double v, const prior::StampedPose& p) { return v < p.t; });
    const prior::StampedPose c0{t0, Eigen::Quaterniond(previous_correction.linear()), previous_correction.translation()};
    const prior::StampedPose c1{t, Eigen::Quaterniond(correction.linear()), correction.translation()};
    // With fresh wheel odometry the odometry poses (which ICP's corrections do not move) veto direction
    // changes the map poses alone would record; an IMU-only prior holds its position: no veto then.
    const bool odometry_informative = localizer.integrator().velocity_fresh(t);
    for (; it != poses.end() && it->t < t; ++it) {
      const double f = std::isfinite(t0) && t > t0 ? (it->t - t0) / (t - t0) : 1.0;
      const Isometry3 odometry = it->isometry();
      recorder.add(it->t, prior::interpolate(c0, c1, f).isometry() * odometry,
                   odometry_informative ? &odometry : nullptr);
    }
    // t itself may lie in a gap of the prior (lost IMU messages; that sweep failed with the cause): the path
    // then goes on from the next pose the prior has.
    if (localizer.integrator().trajectory().covers(t)) {
      const Isometry3 odometry = localizer.integrator().trajectory().at(t);
      recorder.add(t, correction * odometry, odometry_informative ? &odometry : nullptr);
    }
    recorded_until = t;
    previous_correction = correction;
  }

  State(const PipelineConfig& c, const std::filesystem::path& file, const std::string& n, store::MapMetadata meta,
        bool replace)
      : config(c),
        final_name(n),
        db(file, store::MapDatabase::Access::ReadWrite, c.store),
        name(db.name_to_build(n, replace)),
        localizer(c.localizer),
        mapper(c.mapping, create(db, file, name, meta, name != final_name, c.store), mapping::MapMode::Teach),
        map_jobs(mapper, c.mapping.background_update),
        recorder(c.recorder) {}

  // A replacement is taught under MapDatabase::staging_name() and takes the old map's place only when finished:
  // a teach that fails or is interrupted leaves the old map as it was (and keeps what it taught under that name).
  static std::shared_ptr<mapping::CellStorage> create(store::MapDatabase& db, const std::filesystem::path& file,
                                                      const std::string& n, store::MapMetadata meta, bool staging,
                                                      const store::StoreOptions& options) {
    meta.extra["complete"] = "false";
    db.create_map(n, meta, /*replace=*/staging);  // a staging map left by an earlier failed replacement goes
    return std::make_shared<mapping::DatabaseCellStorage>(file, n, /*writable=*/true, options);
  }

  void save_path(const ReferenceTrajectory& path) {
    if (path.size() >= 2) db.write_trajectory(name, "path", path);
  }
};

TeachSession::TeachSession(const PipelineConfig& config, const std::filesystem::path& db, const std::string& name,
                           store::MapMetadata metadata, bool replace)
    : s_(std::make_unique<State>(config, db, name, std::move(metadata), replace)) {}

TeachSession::~TeachSession() {
  if (!s_ || s_->finished) return;
  // An interrupted teach (exception, early return): keep what was mapped and the path so far. Each step on its
  // own: a map flush that fails (the database locked by another writer) must not also cost the path.
  // Destructors must not throw; what was committed before stays committed.
  auto attempt = [](auto&& step) {
    try {
      step();
    } catch (...) {
    }
  };
  attempt([&] { s_->settle_map(); });
  attempt([&] { s_->record_map_failures(); });
  attempt([&] { s_->mapper.flush(); });
  attempt([&] { s_->save_path(s_->finished_path.empty() ? s_->recorder.committed() : s_->finished_path); });
  attempt([&] {
    s_->db.set_metadata(s_->name, "complete", "false");
    s_->db.set_metadata(s_->name, "interrupted_after_sweeps", std::to_string(s_->sweeps));
  });
}

void TeachSession::add_imu(const prior::ImuSample& s) { s_->localizer.add_imu(s); }
void TeachSession::add_wheels(const prior::WheelSample& w) { s_->localizer.add_wheels(w); }
void TeachSession::add_body_velocity(const prior::BodyVelocity& v) { s_->localizer.add_body_velocity(v); }
bool TeachSession::prior_ready() const { return s_->localizer.prior_ready(); }
double TeachSession::prior_newest() const { return s_->localizer.prior_newest(); }
void TeachSession::start(const Isometry3& map_robot, double t) { s_->localizer.initialize(map_robot, t); }
bool TeachSession::started() const { return s_->localizer.initialized(); }
Isometry3 TeachSession::robot_pose(double t) const { return s_->localizer.robot_pose(t); }
std::shared_ptr<const registration::Reference> TeachSession::local_reference() const { return s_->mapper.reference(); }
const ReferenceTrajectory& TeachSession::path_so_far() const { return s_->recorder.committed(); }
const std::string& TeachSession::stored_name() const { return s_->name; }
std::int64_t TeachSession::sweeps() const { return s_->sweeps; }
std::int64_t TeachSession::rejected_sweeps() const { return s_->rejected; }
std::optional<std::string> TeachSession::wait_for_map() {
  return s_->settle_map();
}
std::optional<std::string> TeachSession::take_map_failure() {
  auto& s = *s_;
  s.settle_map();
  if (s.map_failures == 0 || s.map_failure_taken) return std::nullopt;
  s.map_failure_taken = true;
  return s.map_failures == 1 ? s.first_map_failure
                             : s.first_map_failure + " (reported " + std::to_string(s.map_failures) + " times)";
}
std::int64_t TeachSession::map_updates() {
  s_->map_jobs.drain();
  return s_->map_jobs.status().admitted;
}

SweepRecord TeachSession::process_sweep(PointCloud sweep) {
  auto& s = *s_;
  if (s.finished) throw Error("teach: process_sweep() after finish()");
  SweepRecord rec;
  const auto t0 = std::chrono::steady_clock::now();
  // Until a scan founded the map there is nothing to register against: wait for the founding update.
  if (s.map_jobs.status().admitted == 0) s.map_jobs.drain();
  const bool first = s.map_jobs.status().admitted == 0;
  std::shared_ptr<const registration::Reference> reference;
  if (!first) {
    reference = s.mapper.reference();
    if (!reference) {  // the first snapshot (or an empty neighbourhood): wait for an up-to-date one
      s.map_jobs.drain();
      reference = s.mapper.reference(0);
    }
  }
  const auto t1 = std::chrono::steady_clock::now();
  rec.reference_ms = ms_between(t0, t1);
  rec.localization = s.localizer.localize(sweep, reference);
  auto& loc = rec.localization;
  ++s.sweeps;
  if (first && loc.cause == "no reference map") {
    // The first sweep founds the map at the start pose (𝒢 = the robot frame at the start).
    loc.accepted = true;
    loc.cause.clear();
  }
  // The map jobs run in order behind the registration (in the background unless mapping.background_update is
  // false); a job's failure is carried by this record or a later one (rec.map_error), never thrown at this sweep.
  auto t2 = std::chrono::steady_clock::now();
  if (loc.accepted) {
    s.map_jobs.update(std::move(sweep), loc.map_lidar, first ? std::optional<double>() : loc.icp.overlap);
  } else {
    ++s.rejected;
    if (loc.has_pose) s.map_jobs.localize(loc.map_lidar, loc.t);  // keep the window following the prior
  }
  rec.map_wait_ms = ms_between(t2, std::chrono::steady_clock::now());
  // The reference path continues through rejected sweeps (on the prior): the robot did drive there.
  if (loc.t > s.recorded_until) s.record_until(loc.t);
  if (s.sweeps % kCheckpointSweeps == 0) {
    t2 = std::chrono::steady_clock::now();
    s.map_jobs.checkpoint();
    rec.map_wait_ms += ms_between(t2, std::chrono::steady_clock::now());
    s.save_path(s.recorder.committed());
  }
  const auto status = s.map_jobs.status();
  if (status.updates > s.reported_updates) {  // in the background, one or two sweeps back
    s.reported_updates = status.updates;
    rec.map_update_ms = status.last_update.total_ms;
  }
  rec.local_map_points = status.map_points;
  rec.loaded_cells = status.loaded_cells;
  if (auto failure = s.collect_map_failure()) rec.map_error = std::move(*failure);
  rec.processing_ms = ms_between(t0, std::chrono::steady_clock::now());
  return rec;
}

ReferenceTrajectory TeachSession::finish(const ExtraTrajectories& extra) {
  auto& s = *s_;
  if (s.finished) throw Error("teach: finish() called twice");
  s.settle_map();
  s.record_map_failures();  // the map says so, and take_map_failure() returns it
  s.mapper.flush();
  s.finished_path = s.recorder.finish();  // (the recorder is empty now: the destructor saves this copy)
  const ReferenceTrajectory& path = s.finished_path;
  s.save_path(path);
  if (extra)
    for (const auto& [n, traj] : extra(path)) s.db.write_trajectory(s.name, n, traj);
  s.db.set_metadata(s.name, "sweeps", std::to_string(s.sweeps));
  s.db.set_metadata(s.name, "rejected_sweeps", std::to_string(s.rejected));
  s.db.set_metadata(s.name, "complete", "true");
  if (s.name != s.final_name) s.db.rename_map(s.name, s.final_name, /*replace=*/true);
  s.finished = true;
  return path;
}

// ---- repeat side --------------------------------------------------------------------------------------------

namespace {
class RepeatMap final : public LocalMapSource {
 public:
  RepeatMap(const PipelineConfig& c, const std::filesystem::path& db, const std::string& name)
      : mapper_(c.mapping, std::make_shared<mapping::DatabaseCellStorage>(db, name, /*writable=*/false, c.store),
                mapping::MapMode::Repeat) {}
  std::shared_ptr<const registration::Reference> reference_at(const Isometry3& sensor) override {
    mapper_.localize(sensor);
    return mapper_.reference();
  }
  std::int64_t local_points() const override { return mapper_.local_points(); }
  std::int64_t loaded_cells() const override { return static_cast<std::int64_t>(mapper_.loaded_cells()); }

 private:
  mapping::Mapper mapper_;
};
}  // namespace

std::unique_ptr<LocalMapSource> open_repeat_map(const PipelineConfig& config, const std::filesystem::path& db,
                                                const std::string& name) {
  return std::make_unique<RepeatMap>(config, db, name);
}

}  // namespace wiln::teach_repeat

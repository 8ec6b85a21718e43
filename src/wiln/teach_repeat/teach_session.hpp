#pragma once
// The teach phase (report §3.4, Fig. 6 in blue): each sweep is deskewed, registered against the local map,
// inserted into it (ρ, normals, dynamic filter), and the voxel manager moves cells between RAM and the map
// database; the robot poses are kept every d_ref as the reference path. Everything reaches the database as it
// goes: an interrupted teach (crash, kill, exception) keeps every committed cell and the path recorded so far,
// and the map's metadata says the teach did not finish ("complete: false"); a teach replacing a map does all
// that under a staging name and leaves the old map as it was (store::MapDatabase::staging_name).
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "wiln/core/point_cloud.hpp"
#include "wiln/core/reference_path.hpp"
#include "wiln/prior/samples.hpp"
#include "wiln/registration/icp.hpp"
#include "wiln/store/map_database.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"
#include "wiln/teach_repeat/local_map_source.hpp"
#include "wiln/teach_repeat/session.hpp"

namespace wiln::teach_repeat {

class TeachSession {
 public:
  // Creates map `name` in `db` (refuses an existing name unless replace). Throws wiln::Error. A replacement is
  // taught under store::MapDatabase::staging_name(name) and takes the old map's place in finish(), in one
  // transaction: until then, and for good if the teach fails or is interrupted, the old map stays as it was.
  TeachSession(const PipelineConfig& config, const std::filesystem::path& db, const std::string& name,
               store::MapMetadata metadata, bool replace = false);
  ~TeachSession();  // without finish(): flushes what it can and leaves the map marked incomplete
  TeachSession(const TeachSession&) = delete;
  TeachSession& operator=(const TeachSession&) = delete;

  void add_imu(const prior::ImuSample& s);
  void add_wheels(const prior::WheelSample& w);
  void add_body_velocity(const prior::BodyVelocity& v);  // wheel odometry as a twist (recordings, bags)
  bool prior_ready() const;
  double prior_newest() const;
  // The robot's map pose at t (the map frame 𝒢 is the robot frame at the start by convention: identity).
  void start(const Isometry3& map_robot, double t);
  bool started() const;

  SweepRecord process_sweep(PointCloud sweep);
  Isometry3 robot_pose(double t) const;

  // Flushes every loaded cell, writes the reference path — and the trajectories `extra` makes from it (e.g. the
  // simulator's ground truth at the same instants) — and marks the map complete. Returns the reference path.
  using ExtraTrajectories =
      std::function<std::vector<std::pair<std::string, ReferenceTrajectory>>(const ReferenceTrajectory&)>;
  ReferenceTrajectory finish(const ExtraTrajectories& extra = {});
  // Waits for the map jobs handed over so far; a failure among them not yet in a SweepRecord (a caller that
  // must not commit a map missing a scan checks this before finish()).
  std::optional<std::string> wait_for_map();
  // After finish() (or at any time): the first map job that failed during the teach and how many reports there
  // were, once; the map's metadata says the same (map_update_failures, map_update_failure).
  std::optional<std::string> take_map_failure();
  // Scans the map took so far (waits for the jobs handed over).
  std::int64_t map_updates();
  // The newest ICP reference snapshot of the local map (null before the first sweep): what a ROS node publishes
  // as its local map.
  std::shared_ptr<const registration::Reference> local_reference() const;
  // Path so far (decided poses).
  const ReferenceTrajectory& path_so_far() const;
  // The name the map is taught under in the database: the given one, or its staging name while it replaces a
  // map of that name (until finish() renames it).
  const std::string& stored_name() const;
  std::int64_t sweeps() const;
  std::int64_t rejected_sweeps() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace wiln::teach_repeat

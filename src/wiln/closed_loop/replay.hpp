#pragma once
// Teach and localization replayed from a recorded drive (issue 6 `--recording`, issue 7 `--bag`): the same
// pipeline as the closed loop (closed_loop.hpp), fed by recorded sensor streams instead of the simulator, so
// simulated and real recordings take one path through wiln.
//
// A recording cannot be steered, so replaying a repeat drive is offline localization, as the report's analyses
// did on its recorded runs (§5.1): every sweep is localized in the map, the pose is projected onto the
// reference path and the controller's cross-track and heading errors are recorded; the commands the controller
// computes go nowhere. Localization failures are counted as interventions with their cause; the replay then
// gives the pipeline its own dead-reckoned pose again (there is no operator to put the robot back).
//
// Streams arrive in record order, one stream at a time in increasing time. A sweep waits until the prior
// covers its last point (a bag stores a sweep when it ends, the IMU a few milliseconds later) so that it is
// deskewed with the motion it saw. Ground truth is optional (the simulator's, or an RTK / motion-capture
// topic): with it, a teach stores "path.truth" next to its path, and a localization replay of a map that has
// one reports the localization error in the map's local frame exactly as the closed loop does.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "wiln/closed_loop/closed_loop.hpp"
#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/prior/samples.hpp"
#include "wiln/store/map_database.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

namespace wiln::closed_loop {

enum class ReplayMode { Teach, Localize };

struct ReplayOptions {
  std::filesystem::path db;
  std::string map_name;
  // Teach: overwrite an existing map of that name; the metadata stored with the map (source, sensor, ...).
  bool replace = false;
  store::MapMetadata metadata;
  // Localize: follow the path from its end; the robot's map pose at the first sweep (the report's markers),
  // by default the path's first pose.
  bool from_end = false;
  std::optional<Isometry3> initial_pose;
  int max_interventions = 20;  // then the replay stops localizing (the run is abandoned)
  // Seconds of IMU before the first sweep is used: the Madgwick filter's gravity initialization (§3.1).
  double settle = 1.0;
  // Sweeps waiting for the prior; beyond this the oldest is dropped (an IMU stream that stopped).
  std::size_t max_pending_sweeps = 50;
  std::string run_id, path_label, condition;  // for the run series (Table 2 columns)
  std::filesystem::path out;                  // run folder (sweeps.csv, summary.json); empty: none
};

struct ReplayCounts {
  std::int64_t sweeps_received = 0, sweeps_processed = 0;
  std::int64_t dropped_before_start = 0;  // before the prior was ready / settled
  std::int64_t dropped_uncovered = 0;     // never covered by the prior (stream ended, queue overflow)
  std::int64_t dropped_empty = 0;         // no point left
  std::int64_t dropped_after_stop = 0;    // localize: after the goal or after the run was abandoned
  std::int64_t sweeps_without_truth = 0;  // ground truth streamed but not covering the sweep (errors unknown)
  bool truth_path_saved = false;          // teach: the true path was stored with the map (truth covered it all)
};

class Replay {
 public:
  // Teach: creates the map (refuses an existing name unless replace). Localize: loads map + path.
  // Throws wiln::Error on bad options, wiln::FileError on a bad database.
  Replay(ReplayMode mode, const teach_repeat::PipelineConfig& pipeline, const ReplayOptions& options);
  ~Replay();
  Replay(const Replay&) = delete;
  Replay& operator=(const Replay&) = delete;

  void add_imu(const prior::ImuSample& s);
  void add_wheels(const prior::WheelSample& w);
  void add_body_velocity(const prior::BodyVelocity& v);
  void add_truth(double t, const Isometry3& world_robot);  // optional, increasing t
  void add_sweep(PointCloud sweep);                        // stamp = sweep start, descriptor "time" per point

  // Processes what the prior covers, writes the map's path (teach) and the run folder. Call once.
  RunOutcome finish();
  const ReplayCounts& counts() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace wiln::closed_loop

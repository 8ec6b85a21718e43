#pragma once
// Teach and repeat runs in the simulated forest, in lock-step (issue 6): lidar 10 Hz, IMU 100 Hz, wheels,
// commands at 20 Hz; the pipeline's own processing time is measured per sweep (the simulated clock waits for
// it, so the numbers are what the pipeline costs, not what a real robot would have lost to latency).
//
// Ground truth. The map frame 𝒢 is the robot's pose at the teach start. A teach's map drifts from the world
// (that is what ICP mapping does); what matters in repeat is where the robot is relative to the map, so the
// localization error is measured in the map's local frame: at reference pose i, T_𝒢𝒲(i) = x_ref(i) ·
// truth(i)⁻¹ (the teach's estimate against its ground truth), and the repeat error is
// |estimate − T_𝒢𝒲(i) · truth_now|. The cross-track error is reported both as the report does (estimated
// pose against x_ref, §5.1) and physically (true pose against the taught true path: what hits trees).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "wiln/analysis/run_series.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/sim/sim_config.hpp"
#include "wiln/sim/world.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

namespace wiln::closed_loop {

using Progress = std::function<void(double fraction, const std::string& status)>;

struct TeachRunOptions {
  std::string path = "C";          // the world's path the scripted operator drives (A, B, C)
  std::filesystem::path db;        // map database (created if missing)
  std::string map_name;            // default: the path's name
  bool replace = false;            // overwrite an existing map of that name
  double days_after = 0;           // snow accumulation before the teach
  double duration = 0;             // s of driving; 0 = the whole path
  std::uint64_t seed = 1;          // sensor noise / operator
  std::filesystem::path out;       // run folder (per-sweep CSV, summary.json); empty: none
  Progress progress;
};

struct RepeatRunOptions {
  std::filesystem::path db;
  std::string map_name;
  bool from_end = false;           // repeat from the path's end, reversed
  double days_after = 0;           // accumulation since the teach (§5.3)
  std::uint64_t seed = 2;
  // The operator-given start pose (the report's markers): placement error of the robot against it.
  double marker_error_translation = 0.10;  // m
  double marker_error_yaw = 0.02;          // rad
  // An error in the pose the operator gives, on top of the placement error (tests of the refusal to start).
  Isometry3 given_pose_offset = Isometry3::Identity();
  int max_interventions = 8;       // then the run is abandoned
  double operator_delay = 30.0;    // s an intervention costs (walking up, repositioning)
  std::filesystem::path out;
  Progress progress;
};

struct RunOutcome {
  analysis::RunSummary summary;
  analysis::RunSeries series;   // every sweep's record (for plots)
  double wall_s = 0;
  std::filesystem::path folder;
  std::string map_name;
};

// The world is the teach-time world; accumulation (days_after) and the weather of `sim` are applied here.
// `scene` may be shared between runs on the same (unaccumulated) world. Throws wiln::Error on bad options.
RunOutcome run_teach(const sim::World& world, const sim::SimConfig& sim, const teach_repeat::PipelineConfig& pipeline,
                     const TeachRunOptions& options, std::shared_ptr<const sim::Scene> scene = nullptr);
RunOutcome run_repeat(const sim::World& world, const sim::SimConfig& sim, const teach_repeat::PipelineConfig& pipeline,
                      const RepeatRunOptions& options, std::shared_ptr<const sim::Scene> scene = nullptr);

// Names of the extra trajectories a simulated teach stores next to "path".
inline constexpr const char* kTruthTrajectory = "path.truth";  // world ← robot at the same instants

}  // namespace wiln::closed_loop

#pragma once
// A simulator recording (`wiln sim drive --out RUN`, sim/recording.hpp) replayed through the teach or the
// offline localization (replay.hpp): `wiln teach --recording RUN`, `wiln localize --recording RUN`.
#include <filesystem>

#include "wiln/closed_loop/closed_loop.hpp"
#include "wiln/closed_loop/replay.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/sim/run_reader.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

namespace wiln::closed_loop {

// The recording's manifest (sim/run_reader.hpp): extrinsics, track width, world seed and hash, run keys.
using RecordingManifest = sim::RunManifest;
inline RecordingManifest read_recording_manifest(const std::filesystem::path& run) { return sim::read_run_manifest(run); }

// The pipeline with the robot's real extrinsics and track width (the recording's, or the simulator's).
teach_repeat::PipelineConfig with_robot_geometry(teach_repeat::PipelineConfig p, const Isometry3& base_lidar,
                                                 const Isometry3& base_imu, double track_width);

// Streams RUN's IMU, wheels, ground truth and sweeps into `replay` in time order (it does not call finish()).
// Throws wiln::FileError for a missing, truncated or malformed file of the recording, or when its sweeps were
// not written (`--no-sweeps`).
void replay_recording(const std::filesystem::path& run, Replay& replay, const Progress& progress = {});

}  // namespace wiln::closed_loop

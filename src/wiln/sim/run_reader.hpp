#pragma once
// Reading a simulator recording (`wiln sim drive --out RUN`, format "wiln-sim-run" version 1, recording.hpp):
// its manifest and its sweep index. The IMU, wheel and ground-truth files are plain CSV / TUM (prior's and
// core's readers); the sweeps are binary PLY (core io). Used by the replays (closed_loop) and the bag writer.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "wiln/core/transform.hpp"

namespace wiln::sim {

struct RunManifest {
  std::uint64_t world_seed = 0;
  std::string world_hash;
  double world_days_after = 0;
  std::map<std::string, std::string> run;  // path, precipitation, days_after, sensor_seed, completed, ...
  Isometry3 base_lidar = Isometry3::Identity(), base_imu = Isometry3::Identity();  // base_link → sensor
  double track_width = 0;
  std::int64_t sweeps = 0;
  int sweeps_written_every = 1;
  bool sweeps_written = true;
};

// Throws wiln::FileError naming the file and key for a missing or malformed manifest, or another format.
RunManifest read_run_manifest(const std::filesystem::path& run);

struct SweepEntry {
  std::int64_t index = 0;
  double stamp = 0;   // sweep start, s
  std::string file;   // relative to RUN; empty: indexed but not written (--sweep-stride)
};

// sweeps.csv (index,stamp,file,points). Throws wiln::FileError naming the line (column count, a non-number,
// stamps that do not increase).
std::vector<SweepEntry> read_sweep_index(const std::filesystem::path& sweeps_csv);

}  // namespace wiln::sim

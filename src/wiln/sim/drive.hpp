#pragma once
// A whole teach-style run: the scripted operator drives a path of the world (after N days of accumulation,
// under some weather) while the simulator records every sensor to a run folder. What `wiln sim drive` does.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "wiln/sim/sim_config.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {

struct DriveOptions {
  std::string path = "A";          // A, B or C (C = round trip)
  double days_after = 0;           // snow accumulation since the world was generated (§5.3)
  double duration = 0;             // s; 0 = until the operator reaches the path's end
  std::uint64_t seed = 1;          // sensor-noise / operator seed (the world has its own)
  bool write_sweeps = true;        // false: index and poses only (fast, small)
  int sweep_stride = 1;            // write every N-th sweep's PLY (≈ 1.4 MB each at 10 Hz; all are indexed)
  std::function<void(double progress, double t)> progress;  // called about once per simulated second
};

struct DriveSummary {
  double duration = 0, distance = 0, path_length = 0;
  std::int64_t sweeps = 0;
  int collisions = 0, off_trail = 0;
  bool completed = false;
  double wall_seconds = 0;
};

// `config.weather` selects the precipitation. Throws wiln::Error on bad options or an unusable output folder.
DriveSummary run_drive(const World& world, const SimConfig& config, const DriveOptions& options,
                       const std::filesystem::path& out);

}  // namespace wiln::sim

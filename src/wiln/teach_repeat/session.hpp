#pragma once
// What one sweep cost and produced, in teach or repeat: the record the run folders' per-sweep CSV is made of.
#include <cstdint>
#include <limits>
#include <string>

#include "wiln/teach_repeat/localizer.hpp"

namespace wiln::teach_repeat {

struct SweepRecord {
  SweepLocalization localization;
  // Teach: a map update's wall time (insertion + normals + dynamic filter): this sweep's, or with
  // mapping.background_update the latest one that completed since the previous record (one or two sweeps
  // back); NaN when none did, and in repeat.
  double map_update_ms = std::numeric_limits<double>::quiet_NaN();
  double map_wait_ms = 0;       // teach: handing the sweep (and a checkpoint) to the map: waiting for its jobs
  std::string map_error;        // teach: a map job that failed since the previous record (it names its sweep)
  double reference_ms = 0;      // getting the local map's ICP reference (teach: waiting for the founding update and
                                // the first snapshot)
  double processing_ms = 0;     // the whole call, wall clock: deskew + ICP (+ the map update unless in the background)
  std::int64_t local_map_points = 0;  // teach: after the latest completed map job
  std::int64_t loaded_cells = 0;
};

}  // namespace wiln::teach_repeat

#pragma once
// What one sweep cost and produced, in teach or repeat: the record the run folders' per-sweep CSV is made of.
#include <cstdint>
#include <string>

#include "wiln/teach_repeat/localizer.hpp"

namespace wiln::teach_repeat {

struct SweepRecord {
  SweepLocalization localization;
  double map_update_ms = 0;     // teach: insertion + normals + dynamic filter (0 in repeat)
  double reference_ms = 0;      // getting the local map's ICP reference (hot-path share of the voxel manager)
  double processing_ms = 0;     // the whole sweep: deskew + ICP + map update, wall clock
  std::int64_t local_map_points = 0;
  std::int64_t loaded_cells = 0;
};

}  // namespace wiln::teach_repeat

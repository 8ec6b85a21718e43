#pragma once
// The reference trajectory x_ref of a teach (report §3.4): robot poses 𝒢 ← ℛ kept every d_ref, each tagged with
// the segment it belongs to and the driving direction in that segment (ALGORITHMS.md §7: the path is split where
// the driving direction flips or at an in-place turn). Shared by the store (saved with the map), teach
// (recorded), and control (followed), so it lives in core.
#include <cstdint>
#include <vector>

#include "wiln/core/transform.hpp"

namespace wiln {

struct ReferencePose {
  double t = 0;                                  // s, clock of the teach run
  Isometry3 pose = Isometry3::Identity();        // map frame 𝒢 ← robot frame ℛ
  std::int32_t segment = 0;                      // 0, 1, 2… in driving order
  std::int32_t direction = 1;                    // +1 driven forwards, −1 backwards
};

using ReferenceTrajectory = std::vector<ReferencePose>;

}  // namespace wiln

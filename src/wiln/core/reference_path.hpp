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

// The trajectory followed from its end (repeat from the end, report §4.3's A' and B'): reverse order, each pose
// turned by π about its own z axis (the robot drives the route the other way round, in the same direction of
// travel per segment), times counted back from the end, segment ids renumbered so that they increase again.
// Pose i of the result is pose n − 1 − i of the input.
ReferenceTrajectory reversed(const ReferenceTrajectory& trajectory);

}  // namespace wiln

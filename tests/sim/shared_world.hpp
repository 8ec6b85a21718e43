#pragma once
// One full default world (seed 7) shared by the tests of a binary: generating it takes a few seconds.
#include "wiln/sim/world.hpp"

namespace wiln::sim {
inline const World& shared_world() {
  static const World w = generate_world(WorldConfig{}, 7);
  return w;
}
}  // namespace wiln::sim

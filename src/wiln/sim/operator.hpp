#pragma once
// A scripted human operator for the teach phase: drives a path like a person with a joystick would — about
// 1–1.5 m/s, slower in curves, with small steering noise — and turns on the spot where the path reverses
// (path C's round trip). Pure pursuit on the path's centreline with monotonic progress along it.
#include <cstdint>

#include "wiln/sim/paths.hpp"
#include "wiln/sim/rng.hpp"
#include "wiln/sim/sim_config.hpp"
#include "wiln/sim/vehicle.hpp"

namespace wiln::sim {

class Operator {
 public:
  Operator(Path path, const OperatorConfig& c, std::uint64_t seed);
  Command command(double x, double y, double yaw, double dt);
  bool done() const { return done_; }
  double progress() const { return arc_; }  // arc length reached along the path, m
  const Path& path() const { return path_; }
  double cross_track() const { return cross_; }

 private:
  Path path_;
  OperatorConfig c_;
  Rng rng_;
  double arc_ = 0, cross_ = 0, noise_ = 0, elapsed_ = 0;
  bool done_ = false, spinning_ = false;
};

}  // namespace wiln::sim

#include "wiln/sim/drive.hpp"

#include <chrono>
#include <cmath>

#include "wiln/core/error.hpp"
#include "wiln/sim/operator.hpp"
#include "wiln/sim/recording.hpp"
#include "wiln/sim/simulator.hpp"
#include "wiln/sim/weather.hpp"

namespace wiln::sim {

DriveSummary run_drive(const World& base, const SimConfig& config, const DriveOptions& o,
                       const std::filesystem::path& out) {
  const auto wall0 = std::chrono::steady_clock::now();
  World world = base;
  if (o.days_after > 0) apply_accumulation(world, o.days_after, config.weather);
  const Path path = world.paths.drive_path(o.path);
  RunRecorder rec(out, o.write_sweeps, o.sweep_stride);
  Simulator sim(world, config, o.seed);
  const Eigen::Vector2d start = path.points.front();
  sim.reset(start.x(), start.y(), path.heading_at(0.5));
  Operator op(path, config.op, o.seed);

  DriveSummary sum;
  sum.path_length = path.length();
  const double dt = 0.05;  // the operator reacts at 20 Hz
  const double limit = o.duration > 0 ? o.duration : 3.0 * path.length() / config.op.min_speed + 60;
  double stuck = 0, next_report = 0;
  bool off = false;
  Eigen::Vector2d prev = start;
  while (sim.time() < limit - 1e-9 && !op.done()) {
    const auto& s = sim.vehicle();
    const Command cmd = op.command(s.x, s.y, s.yaw, dt);
    StepOutput step = sim.step(dt, cmd);
    const auto& s2 = sim.vehicle();
    const Eigen::Vector2d p(s2.x, s2.y);
    sum.distance += (p - prev).norm();
    prev = p;
    // Leaving the trail corridor is an intervention too (the report's limit: the trail half-width, §5.4).
    const double half = 0.5 * path.width_at(op.progress());
    const bool now_off = op.cross_track() > half;
    if (now_off && !off) {
      step.events.push_back({sim.time(), "off_trail", "cross-track " + std::to_string(op.cross_track()) + " m"});
      ++sum.off_trail;
    }
    off = now_off;
    stuck = (std::abs(s2.v) < 0.01 && std::abs(s2.omega) < 0.01 && !op.done()) ? stuck + dt : 0.0;
    rec.write(step);
    if (stuck > 20) {
      StepOutput ev;
      ev.events.push_back({sim.time(), "aborted", "no motion for 20 s"});
      rec.write(ev);
      break;
    }
    if (o.progress && sim.time() >= next_report) {
      o.progress(op.progress() / path.length(), sim.time());
      next_report += 1.0;
    }
  }
  sum.duration = sim.time();
  sum.sweeps = rec.sweeps();
  sum.collisions = sim.collisions();
  sum.completed = op.done();
  rec.finish(sim, {{"path", o.path},
                   {"precipitation", config.weather.precipitation},
                   {"intensity_mm_h", std::to_string(config.weather.intensity)},
                   {"days_after", std::to_string(o.days_after)},
                   {"sensor_seed", std::to_string(o.seed)},
                   {"completed", op.done() ? "true" : "false"},
                   {"off_trail_events", std::to_string(sum.off_trail)},
                   {"distance_m", std::to_string(sum.distance)}});
  sum.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return sum;
}

}  // namespace wiln::sim

#pragma once
// Paths and a kinematic vehicle for the path-following tests.
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "wiln/control/oe_controller.hpp"
#include "wiln/core/reference_path.hpp"

namespace wiln::control::test {

inline constexpr double kPi = std::numbers::pi;

struct Sample2D {
  double x, y, heading;  // heading = direction of travel
};

// A trajectory from planar samples: robot yaw = heading (forwards) or heading + π (backwards).
inline ReferenceTrajectory make_trajectory(const std::vector<Sample2D>& pts, int direction = 1, int segment = 0,
                                           double t0 = 0) {
  ReferenceTrajectory out;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    ReferencePose r;
    r.t = t0 + 0.1 * static_cast<double>(i);
    const double yaw = pts[i].heading + (direction < 0 ? kPi : 0.0);
    r.pose = from_xyz_rpy(pts[i].x, pts[i].y, 0, 0, 0, yaw);
    r.segment = segment;
    r.direction = direction;
    out.push_back(r);
  }
  return out;
}

inline void append(ReferenceTrajectory& a, const ReferenceTrajectory& b) { a.insert(a.end(), b.begin(), b.end()); }

// Straight line from (x0, y0) along `heading`, `length` metres, one sample every `step`.
inline std::vector<Sample2D> line(double x0, double y0, double heading, double length, double step = 0.05) {
  std::vector<Sample2D> v;
  const int n = static_cast<int>(std::round(length / step));
  for (int i = 0; i <= n; ++i)
    v.push_back({x0 + i * step * std::cos(heading), y0 + i * step * std::sin(heading), heading});
  return v;
}

// Arc starting at (x0, y0) with heading h0, signed curvature 1/radius (> 0 left), `length` metres.
inline std::vector<Sample2D> arc(double x0, double y0, double h0, double radius, bool left, double length,
                                 double step = 0.05) {
  std::vector<Sample2D> v;
  const int n = static_cast<int>(std::round(length / step));
  const double sgn = left ? 1 : -1;
  const double cx = x0 - sgn * radius * std::sin(h0), cy = y0 + sgn * radius * std::cos(h0);
  for (int i = 0; i <= n; ++i) {
    const double h = h0 + sgn * i * step / radius;
    v.push_back({cx + sgn * radius * std::sin(h), cy - sgn * radius * std::cos(h), h});
  }
  return v;
}

inline std::vector<Sample2D> concat(std::vector<Sample2D> a, const std::vector<Sample2D>& b) {
  if (b.empty()) return a;
  a.insert(a.end(), b.begin() + (a.empty() ? 0 : 1), b.end());  // b starts where a ends
  return a;
}

// Kinematic unicycle; optional first-order response of the actual velocities to the command (time constant
// tau) and a pure command latency (whole steps).
struct Unicycle {
  explicit Unicycle(Pose2D start) : pose(start) {}
  Pose2D pose;
  double tau = 0;       // s
  int latency_steps = 0;
  double v = 0, omega = 0;
  std::vector<Command> queue;

  void step(const Command& cmd, double dt) {
    queue.push_back(cmd);
    Command c = queue.front();
    if (static_cast<int>(queue.size()) > latency_steps) queue.erase(queue.begin());
    else c = Command{};
    const double a = tau > 0 ? 1 - std::exp(-dt / tau) : 1.0;
    v += a * (c.v - v);
    omega += a * (c.omega - omega);
    // Exact integration of a constant (v, ω) over dt.
    if (std::abs(omega) > 1e-9) {
      const double h1 = pose.yaw + omega * dt;
      pose.x += v / omega * (std::sin(h1) - std::sin(pose.yaw));
      pose.y -= v / omega * (std::cos(h1) - std::cos(pose.yaw));
      pose.yaw = h1;
    } else {
      pose.x += v * dt * std::cos(pose.yaw);
      pose.y += v * dt * std::sin(pose.yaw);
    }
  }
};

struct Trace {
  std::vector<ControlOutput> outputs;
  std::vector<Pose2D> poses;
  ControlStatus final_status = ControlStatus::Following;
  double time = 0;
};

// Runs controller + vehicle at `dt` until a stop status or `max_time`. `perturb` may move the vehicle.
inline Trace run(OrthogonalExponentialController& ctl, Unicycle& car, double dt, double max_time,
                 const std::function<void(double t, Unicycle&)>& perturb = {}) {
  Trace tr;
  for (double t = 0; t < max_time; t += dt) {
    if (perturb) perturb(t, car);
    const ControlOutput out = ctl.update(car.pose);
    tr.outputs.push_back(out);
    tr.poses.push_back(car.pose);
    tr.time = t;
    if (is_stopped(out.status)) {
      tr.final_status = out.status;
      return tr;
    }
    car.step(out.command, dt);
  }
  tr.final_status = ctl.status();
  return tr;
}

}  // namespace wiln::control::test

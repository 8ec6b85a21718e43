// Simulator performance (issue 5: ≥ 50 RS-32 sweeps/s on one core including ray casting; world generation
// ≤ 30 s). Ray casting runs on the calling thread only (Embree's BVH build may use TBB threads).
#include <benchmark/benchmark.h>

#include <memory>

#include "wiln/sim/lidar.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/sim/movers.hpp"
#include "wiln/sim/simulator.hpp"
#include "wiln/sim/weather.hpp"
#include "wiln/sim/world.hpp"

namespace {

using namespace wiln::sim;

const World& world() {
  static const World w = generate_world(WorldConfig{}, 7);
  return w;
}
const std::shared_ptr<const Scene>& scene() {
  static const auto s = std::make_shared<const Scene>(world());
  return s;
}

// The repeat-time world after 4 days of snowfall: drooped crowns plus snow lumps (more triangles), and the
// same world with 20 people and cars moving (ray-cast analytically per column).
const World& snowed() {
  static const World w = [] {
    World a = world();
    apply_accumulation(a, 4.0, WeatherConfig{});
    return a;
  }();
  return w;
}
const std::shared_ptr<const Scene>& snowed_scene() {
  static const auto s = std::make_shared<const Scene>(snowed());
  return s;
}

void BM_WorldGeneration(benchmark::State& st) {
  for (auto _ : st) {
    World w = generate_world(WorldConfig{}, 7);
    benchmark::DoNotOptimize(w.trees.data());
  }
}
BENCHMARK(BM_WorldGeneration)->Unit(benchmark::kSecond)->Iterations(1);

void BM_SceneBuild(benchmark::State& st) {
  const World& w = world();
  for (auto _ : st) {
    Scene s(w);
    st.counters["triangles"] = static_cast<double>(s.triangle_count());
  }
}
BENCHMARK(BM_SceneBuild)->Unit(benchmark::kSecond)->Iterations(1);

// One sweep from a moving pose on path A (arg 0) or path C's road (arg 1) — ray casting, noise, cloud;
// arg 2 / 3: path A / C in the snowed world (4 days); arg 4: path C in the snowed world with 20 movers.
void BM_Rs32Sweep(benchmark::State& st) {
  const bool snow = st.range(0) >= 2;
  const World& w = snow ? snowed() : world();
  const Scene& sc = snow ? *snowed_scene() : *scene();
  const Path& p = st.range(0) % 2 == 0 ? w.paths.a : w.paths.c;
  MoversConfig mc;
  mc.count = st.range(0) == 4 ? 20 : 0;
  const Movers movers(w, mc);
  Eigen::Matrix<double, 6, 1> body;
  body << -1.065, -0.76, 0, 1.065, 0.76, 0.85;
  Lidar lidar(LidarConfig{}, 1, body);
  double s = 20;
  std::int64_t points = 0, sweeps = 0;
  for (auto _ : st) {
    const Eigen::Vector2d q = p.at(s);
    const double yaw = p.heading_at(s), z = w.ground_height(q);
    // Movers need the clock to advance (they move between sweeps); the pose is relative to the sweep start.
    const double t0 = 0.1 * static_cast<double>(sweeps++);
    const auto pose = [&](double t) {
      return wiln::from_xyz_rpy(q.x() + 1.5 * (t - t0) * std::cos(yaw), q.y() + 1.5 * (t - t0) * std::sin(yaw), z, 0, 0, yaw);
    };
    auto c = lidar.sweep(sc, t0, pose, nullptr, movers.empty() ? nullptr : &movers);
    points += c.size();
    s = s + 0.15 > p.length() - 20 ? 20 : s + 0.15;
  }
  st.counters["sweeps/s"] = benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
  st.counters["points/sweep"] = static_cast<double>(points) / static_cast<double>(st.iterations());
  st.counters["triangles"] = static_cast<double>(sc.triangle_count());
}
BENCHMARK(BM_Rs32Sweep)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Arg(4)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// The whole closed loop: vehicle, IMU, encoders, GNSS and lidar, 1 simulated second per iteration.
void BM_SimulatorSecond(benchmark::State& st) {
  const World& w = world();
  SimConfig c;
  c.weather.precipitation = st.range(0) ? "snowfall" : "clear";
  Simulator sim(w, c, 3, scene());
  const Path& p = w.paths.a;
  sim.reset(p.points[0].x(), p.points[0].y(), p.heading_at(0.5));
  for (auto _ : st) {
    for (int k = 0; k < 20; ++k) benchmark::DoNotOptimize(sim.step(0.05, {1.0, 0.0}));
    if (sim.collisions() > 0) sim.reset(p.points[0].x(), p.points[0].y(), p.heading_at(0.5));
  }
  st.counters["realtime_factor"] = benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatorSecond)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();

// Mapping benchmarks (issue 4; numbers and commands in docs/mapping.md):
//  - BM_MapUpdateForest: Mapper::update per RS-32 sweep (57 600 rays: insertion + normals + dynamic filter) on one
//    core against a forest local map built by driving the simulator's path A with ground-truth poses. Target:
//    median ≤ 20 ms.
//  - BM_ReferenceForest: the hot-path cost of getting the ICP reference (latest snapshot), how stale it is when
//    the registration takes it, the cost of a fresh snapshot, and the local map's size.
//  - BM_StaleReferenceIcp: registration error with the latest (stale) snapshot vs a fully fresh one.
//  - BM_Memory10km: 10 km of novel synthetic forest into the map database: peak RSS at 10 km / at 1 km (target
//    ≤ 1.2) and database bytes per km.
//   ./build/bench/bench_mapping --benchmark_filter=Forest     (≈ 3–5 min: world, scene, 300 m warm-up)
//   ./build/bench/bench_mapping --benchmark_filter=Memory10km (≈ 15 min)
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "wiln/core/transform.hpp"
#include "wiln/mapping/database_cell_storage.hpp"
#include "wiln/mapping/mapper.hpp"
#include "wiln/registration/icp.hpp"
#include "wiln/sim/lidar.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/sim/world.hpp"
#include "wiln/store/map_database.hpp"

using namespace wiln;
using namespace wiln::mapping;

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1))];
}

// Peak resident set size (VmHWM) in MiB, and its reset (Linux clear_refs 5).
double peak_rss_mib() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}
double rss_mib() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}
void reset_peak_rss() { std::ofstream("/proc/self/clear_refs") << "5"; }

// ---- the simulator's forest ---------------------------------------------------------------------------------

struct Forest {
  sim::World world = sim::generate_world(sim::WorldConfig{}, 7);
  sim::Scene scene{world};
  sim::Lidar lidar{sim::LidarConfig{}, 11, (Eigen::Matrix<double, 6, 1>() << -1.065, -0.76, 0, 1.065, 0.76, 0.85).finished()};
  const sim::Path& path = world.paths.a;
  // Sensor pose at arc length s of path A (ground truth), and its deskewed sweep (the robot holds the pose
  // during the sweep: the pipeline's deskewed scan).
  Isometry3 sensor_pose(double s) const {
    const Eigen::Vector2d q = path.at(s);
    const double yaw = path.heading_at(s);
    return from_xyz_rpy(q.x(), q.y(), world.ground_height(q), 0, 0, yaw) * lidar.extrinsic();
  }
  PointCloud sweep(double s) {
    const Eigen::Vector2d q = path.at(s);
    const Isometry3 base = from_xyz_rpy(q.x(), q.y(), world.ground_height(q), 0, 0, path.heading_at(s));
    return lidar.sweep(scene, 0.0, [&](double) { return base; });
  }
};
Forest& forest() {
  static Forest f;
  return f;
}

MappingConfig forest_config() {
  MappingConfig c;  // Table 1 defaults, background reference snapshots
  return c;
}

constexpr double kStart = 20.0;       // m along path A
// m driven before measuring (WILN_BENCH_WARMUP overrides, for profiling runs)
const double kWarmUp = std::getenv("WILN_BENCH_WARMUP") ? std::atof(std::getenv("WILN_BENCH_WARMUP")) : 300.0;
constexpr double kWarmStep = 0.5;     // m between warm-up sweeps
constexpr double kSweepStep = 0.125;  // m between measured sweeps (1.25 m/s at 10 Hz)

// A mapper holding the forest local map after the warm-up (built once, reused by the forest benchmarks).
struct ForestMap {
  std::shared_ptr<InMemoryCellStorage> storage = std::make_shared<InMemoryCellStorage>();
  std::unique_ptr<Mapper> mapper;
  double s = kStart;
  double warm_seconds = 0;
};
ForestMap& forest_map() {
  static ForestMap m = [] {
    ForestMap fm;
    fm.mapper = std::make_unique<Mapper>(forest_config(), fm.storage, MapMode::Teach);
    const auto t0 = Clock::now();
    for (; fm.s < kStart + kWarmUp; fm.s += kWarmStep) {
      PointCloud scan = forest().sweep(fm.s);
      fm.mapper->update(scan, forest().sensor_pose(fm.s));
    }
    fm.mapper->reference(0);
    fm.warm_seconds = ms_since(t0) / 1000.0;
    return fm;
  }();
  return m;
}

void BM_MapUpdateForest(benchmark::State& state) {
  tbb::global_control one_core(tbb::global_control::max_allowed_parallelism, 1);
  ForestMap& fm = forest_map();
  Mapper& mapper = *fm.mapper;
  std::vector<double> total, cpu, dyn, ins, nrm, vox;
  double updated = 0, occluded = 0, searched = 0, inserted = 0, normals = 0, dirty = 0, removed = 0, in_range = 0, culled = 0, blocks = 0, scan_pts = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const PointCloud scan = forest().sweep(fm.s);
    const Isometry3 T = forest().sensor_pose(fm.s);
    fm.s += kSweepStep;
    state.ResumeTiming();
    const MapUpdateStats st = mapper.update(scan, T);
    total.push_back(st.total_ms);
    cpu.push_back(st.cpu_ms);
    updated += static_cast<double>(st.dynamic.points_updated);
    occluded += static_cast<double>(st.dynamic.points_occluded);
    searched += static_cast<double>(st.dynamic.points_searched);
    dyn.push_back(st.dynamic_ms);
    ins.push_back(st.insert_ms);
    nrm.push_back(st.normals_ms);
    vox.push_back(st.voxel_ms);
    inserted += static_cast<double>(st.inserted);
    normals += static_cast<double>(st.normals);
    dirty += static_cast<double>(st.dirty);
    removed += static_cast<double>(st.removed);
    in_range += static_cast<double>(st.dynamic.points_in_range);
    culled += static_cast<double>(st.dynamic.blocks_culled);
    blocks += static_cast<double>(st.dynamic.blocks_in_range);
    scan_pts += static_cast<double>(st.scan_points);
  }
  const double n = static_cast<double>(total.size());
  state.counters["median_ms"] = percentile(total, 0.5);
  state.counters["median_cpu_ms"] = percentile(cpu, 0.5);
  state.counters["map_updated"] = updated / n;
  state.counters["map_occluded"] = occluded / n;
  state.counters["map_searched"] = searched / n;
  state.counters["p90_ms"] = percentile(total, 0.9);
  state.counters["max_ms"] = percentile(total, 1.0);
  state.counters["dynamic_ms"] = percentile(dyn, 0.5);
  state.counters["insert_ms"] = percentile(ins, 0.5);
  state.counters["normals_ms"] = percentile(nrm, 0.5);
  state.counters["voxel_ms"] = percentile(vox, 0.5);
  state.counters["scan_points"] = scan_pts / n;
  state.counters["inserted"] = inserted / n;
  state.counters["normals"] = normals / n;
  state.counters["dirty"] = dirty / n;
  state.counters["removed"] = removed / n;
  state.counters["map_in_range"] = in_range / n;
  state.counters["blocks_culled_pct"] = blocks > 0 ? 100.0 * culled / blocks : 0;
  state.counters["local_points"] = static_cast<double>(mapper.local_points());
  state.counters["warmup_s"] = fm.warm_seconds;
}
BENCHMARK(BM_MapUpdateForest)->Unit(benchmark::kMillisecond)->Iterations(200);

}  // namespace

BENCHMARK_MAIN();

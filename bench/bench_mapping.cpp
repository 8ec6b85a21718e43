// Mapping benchmarks (issue 4; numbers and commands in BENCHMARKS.md "Mapping", design in docs/mapping.md):
//  - BM_MapUpdateForest/<threads>: Mapper::update per RS-32 sweep (57 600 rays: insertion + normals + dynamic
//    filter) against a forest local map built by driving the simulator's path A with ground-truth poses (the
//    warm-up uses every core; the measured sweeps WILN_BENCH_THREADS threads, default "1,2", each count continuing
//    the drive). Target: median ≤ 20 ms on one core.
//  - BM_Memory10km: 10 km of a synthetic forest in teach into the SQLite map database (DatabaseCellStorage), at a
//    quarter of the RS-32's azimuth resolution: RSS, peak RSS, local-map points and database size every 500 m;
//    peak RSS at the end / at 1 km (target ≤ 1.2) and database MiB per km.
//   ./build/bench/bench_mapping --benchmark_filter=Forest      (≈ 5–10 min: world, scene, 300 m warm-up)
//   ./build/bench/bench_mapping --benchmark_filter=Memory10km  (≈ 3 min of CPU; WILN_BENCH_MEM_STEP=4 halves it)
// Environment: WILN_BENCH_WARMUP (m of warm-up, default 300), WILN_BENCH_ITERS (measured sweeps, default 200),
// WILN_BENCH_RHO, WILN_BENCH_NORMALS_DELAY (mapping overrides), WILN_BENCH_THREADS, WILN_BENCH_KM (default 10), WILN_BENCH_MEM_STEP (m between sweeps, default 2), WILN_BENCH_AB
// (1: alternate the current and the previous query paths sweep by sweep; old_* counters).
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <map>
#include <fstream>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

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
  // WILN_BENCH_RHO: another ρ (the one-core profile's 0.2 m, for instance)
  if (const char* rho = std::getenv("WILN_BENCH_RHO")) c.min_distance_new_point = std::atof(rho);
  // WILN_BENCH_NORMALS_DELAY: another normals.recompute_delay (0: every old point's normal at once)
  if (const char* d = std::getenv("WILN_BENCH_NORMALS_DELAY")) c.surface_normals.recompute_delay = std::atoi(d);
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

// Per-sweep costs and work of a series of map updates, reported as benchmark counters (medians for times,
// means for counts).
class UpdateTally {
 public:
  void add(const MapUpdateStats& st) {
    total_.push_back(st.total_ms);
    cpu_.push_back(st.cpu_ms);
    dyn_.push_back(st.dynamic_ms);
    ins_.push_back(st.insert_ms);
    nrm_.push_back(st.normals_ms);
    vox_.push_back(st.voxel_ms);
    const std::pair<const char*, double> counts[] = {
        {"map_updated", static_cast<double>(st.dynamic.points_updated)},
        {"map_occluded", static_cast<double>(st.dynamic.points_occluded)},
        {"map_searched", static_cast<double>(st.dynamic.points_searched)},
        {"map_no_beam", static_cast<double>(st.dynamic.points_no_beam)},
        {"map_short_beam", static_cast<double>(st.dynamic.points_short_beam)},
        {"map_in_range", static_cast<double>(st.dynamic.points_in_range)},
        {"scan_points", static_cast<double>(st.scan_points)},
        {"inserted", static_cast<double>(st.inserted)},
        {"normals", static_cast<double>(st.normals)},
        {"dirty", static_cast<double>(st.dirty)},
        {"normal_searches", static_cast<double>(st.normal_searches)},
        {"normals_waiting", static_cast<double>(st.normals_waiting)},
        {"removed", static_cast<double>(st.removed)}};
    for (const auto& [name, value] : counts) sums_[name] += value;
    culled_ += static_cast<double>(st.dynamic.blocks_culled);
    blocks_ += static_cast<double>(st.dynamic.blocks_in_range);
  }
  std::size_t sweeps() const { return total_.size(); }
  void report(benchmark::State& state, const std::string& prefix) const {
    if (total_.empty()) return;
    const double n = static_cast<double>(total_.size());
    state.counters[prefix + "median_ms"] = percentile(total_, 0.5);
    state.counters[prefix + "median_cpu_ms"] = percentile(cpu_, 0.5);
    state.counters[prefix + "p90_ms"] = percentile(total_, 0.9);
    state.counters[prefix + "max_ms"] = percentile(total_, 1.0);
    // Stage times: CPU time of the calling thread (with more than one thread the workers' share is not counted).
    state.counters[prefix + "dynamic_ms"] = percentile(dyn_, 0.5);
    state.counters[prefix + "insert_ms"] = percentile(ins_, 0.5);
    state.counters[prefix + "normals_ms"] = percentile(nrm_, 0.5);
    state.counters[prefix + "voxel_ms"] = percentile(vox_, 0.5);
    for (const auto& [name, sum] : sums_) state.counters[prefix + name] = sum / n;
    state.counters[prefix + "blocks_culled_pct"] = blocks_ > 0 ? 100.0 * culled_ / blocks_ : 0;
  }

 private:
  std::vector<double> total_, cpu_, dyn_, ins_, nrm_, vox_;
  std::map<std::string, double> sums_;
  double culled_ = 0, blocks_ = 0;
};

void BM_MapUpdateForest(benchmark::State& state) {
  ForestMap& fm = forest_map();  // warm-up with every core
  const int threads = static_cast<int>(state.range(0));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  Mapper& mapper = *fm.mapper;
  const double s0 = fm.s;
  // WILN_BENCH_AB=1: odd sweeps run the query paths as they were before (mapping::detail::legacy_paths: no
  // occupancy early-out in run_range, no own-voxel-first ρ check), even sweeps the current ones: old and new on
  // neighbouring sweeps of the same run (same map, same load), reported with the old_ prefix; the other
  // counters are the new sweeps only.
  const bool ab = std::getenv("WILN_BENCH_AB") && std::atoi(std::getenv("WILN_BENCH_AB")) != 0;
  UpdateTally current, legacy_tally;
  int sweep = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const PointCloud scan = forest().sweep(fm.s);
    const Isometry3 T = forest().sensor_pose(fm.s);
    fm.s += kSweepStep;
    const bool legacy = ab && (sweep++ % 2 == 1);
    mapping::detail::legacy_paths = legacy;
    state.ResumeTiming();
    const MapUpdateStats st = mapper.update(scan, T);
    mapping::detail::legacy_paths = false;
    (legacy ? legacy_tally : current).add(st);
  }
  state.counters["threads"] = threads;
  state.counters["path_m"] = s0;
  current.report(state, "");
  state.counters["local_points"] = static_cast<double>(mapper.local_points());
  state.counters["warmup_s"] = fm.warm_seconds;
  if (legacy_tally.sweeps() > 0) legacy_tally.report(state, "old_");
}

// ---- memory over a long drive --------------------------------------------------------------------------------

// A synthetic forest without end: flat ground with gentle hills and trees on a hashed 4 m grid (half the cells hold
// one, radius 0.1–0.35 m), cast by a 32-ring lidar (−25° … +15°) with `azimuth_step` rad between rays and 2 cm of
// range noise. Cheap enough for thousands of sweeps; the same place always holds the same trees.
struct SyntheticForest {
  static constexpr double kTreeCell = 4.0;
  struct Tree {
    Eigen::Vector2d c;
    double r, top;
  };
  static double ground(double x, double y) { return 1.5 * std::sin(x / 90.0) * std::cos(y / 70.0); }
  static std::uint64_t hash(std::int64_t i, std::int64_t j) {
    std::uint64_t z = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL ^ static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4FULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  static double unit(std::uint64_t h, int k) { return static_cast<double>((h >> (8 * k)) & 0xFF) / 255.0; }
  // The path: a sinuous line along x, arc length ≈ x.
  static Eigen::Vector2d path(double s) { return {s, 40.0 * std::sin(s / 200.0)}; }
  static Isometry3 sensor_pose(double s) {
    const Eigen::Vector2d p = path(s), q = path(s + 0.5);
    const double yaw = std::atan2(q.y() - p.y(), q.x() - p.x());
    return from_xyz_rpy(p.x(), p.y(), ground(p.x(), p.y()) + 1.5, 0, 0, yaw);
  }
  static std::vector<Tree> trees_near(const Eigen::Vector2d& c, double range) {
    std::vector<Tree> out;
    const auto i0 = static_cast<std::int64_t>(std::floor((c.x() - range) / kTreeCell));
    const auto i1 = static_cast<std::int64_t>(std::floor((c.x() + range) / kTreeCell));
    const auto j0 = static_cast<std::int64_t>(std::floor((c.y() - range) / kTreeCell));
    const auto j1 = static_cast<std::int64_t>(std::floor((c.y() + range) / kTreeCell));
    for (std::int64_t i = i0; i <= i1; ++i)
      for (std::int64_t j = j0; j <= j1; ++j) {
        const std::uint64_t h = hash(i, j);
        if (unit(h, 0) < 0.5) continue;
        Tree t;
        t.c = Eigen::Vector2d((static_cast<double>(i) + 0.15 + 0.7 * unit(h, 1)) * kTreeCell,
                              (static_cast<double>(j) + 0.15 + 0.7 * unit(h, 2)) * kTreeCell);
        // Keep the track clear (3 m each side of the path).
        if (std::abs(t.c.y() - 40.0 * std::sin(t.c.x() / 200.0)) < 3.0) continue;
        t.r = 0.1 + 0.25 * unit(h, 3);
        t.top = ground(t.c.x(), t.c.y()) + 8.0 + 8.0 * unit(h, 4);
        if ((t.c - c).norm() < range + t.r) out.push_back(t);
      }
    return out;
  }
  static PointCloud sweep(const Isometry3& T, double azimuth_step, double range, std::mt19937_64& rng) {
    const Eigen::Vector3d o = T.translation();
    const std::vector<Tree> trees = trees_near(o.head<2>(), range);
    // Trees by world azimuth bucket (1°) of the angular interval they cover.
    constexpr int kBuckets = 360;
    std::vector<std::vector<int>> bucket(kBuckets);
    for (int t = 0; t < static_cast<int>(trees.size()); ++t) {
      const Eigen::Vector2d d = trees[static_cast<std::size_t>(t)].c - o.head<2>();
      const double dist = d.norm(), half = dist > trees[static_cast<std::size_t>(t)].r ? std::asin(trees[static_cast<std::size_t>(t)].r / dist) : M_PI;
      const double az = std::atan2(d.y(), d.x());
      const int b0 = static_cast<int>(std::floor((az - half) * kBuckets / (2 * M_PI)));
      const int b1 = static_cast<int>(std::floor((az + half) * kBuckets / (2 * M_PI)));
      for (int b = b0; b <= std::min(b1, b0 + kBuckets - 1); ++b) bucket[static_cast<std::size_t>(((b % kBuckets) + kBuckets) % kBuckets)].push_back(t);
    }
    std::normal_distribution<double> noise(0.0, 0.02);
    const int columns = static_cast<int>(std::lround(2 * M_PI / azimuth_step));
    PointCloud out(32 * columns);
    Eigen::Index n = 0;
    const Eigen::Matrix3d R = T.linear();
    for (int c = 0; c < columns; ++c) {
      const double az_s = -M_PI + (c + 0.5) * 2 * M_PI / columns;
      for (int ring = 0; ring < 32; ++ring) {
        const double el = (-25.0 + 40.0 * ring / 31.0) * M_PI / 180.0;
        const Eigen::Vector3d d_s(std::cos(el) * std::cos(az_s), std::cos(el) * std::sin(az_s), std::sin(el));
        const Eigen::Vector3d d = R * d_s;
        double best = range;
        // Ground: march the height function in 1 m steps, then bisect.
        if (d.z() < 0) {
          double t0 = 0, t1 = 0;
          bool hit = false;
          for (double t = 1.0; t < best; t += 1.0) {
            const Eigen::Vector3d p = o + t * d;
            if (p.z() <= ground(p.x(), p.y())) {
              t0 = t - 1.0;
              t1 = t;
              hit = true;
              break;
            }
          }
          if (hit) {
            for (int it = 0; it < 20; ++it) {
              const double tm = 0.5 * (t0 + t1);
              const Eigen::Vector3d p = o + tm * d;
              (p.z() <= ground(p.x(), p.y()) ? t1 : t0) = tm;
            }
            best = t1;
          }
        }
        const double az_w = std::atan2(d.y(), d.x());
        const int b = std::clamp(static_cast<int>(std::floor((az_w + M_PI) * kBuckets / (2 * M_PI))), 0, kBuckets - 1);
        const int bb = (b + kBuckets / 2) % kBuckets;  // buckets were filled from atan2 in [−π, π]: shift
        for (const int ti : bucket[static_cast<std::size_t>(bb)]) {
          const Tree& tr = trees[static_cast<std::size_t>(ti)];
          const Eigen::Vector2d oc = o.head<2>() - tr.c, dh = d.head<2>();
          const double a = dh.squaredNorm(), bq = oc.dot(dh), cq = oc.squaredNorm() - tr.r * tr.r;
          const double disc = bq * bq - a * cq;
          if (a < 1e-12 || disc < 0) continue;
          const double t = (-bq - std::sqrt(disc)) / a;
          if (t <= 0.5 || t >= best) continue;
          const double z = o.z() + t * d.z();
          if (z > tr.top || z < ground(tr.c.x(), tr.c.y()) - 0.5) continue;
          best = t;
        }
        if (best >= range) continue;
        out.points().col(n++) = (d_s * (best + noise(rng))).cast<float>();
      }
    }
    out.resize(n);
    return out;
  }
};

std::int64_t file_bytes(const std::filesystem::path& p) {
  std::error_code ec;
  std::int64_t total = 0;
  for (const char* suffix : {"", "-wal", "-shm"}) {
    const auto sz = std::filesystem::file_size(p.string() + suffix, ec);
    if (!ec) total += static_cast<std::int64_t>(sz);
  }
  return total;
}

// Drives WILN_BENCH_KM km (default 10) of the synthetic forest in teach with the map database as the voxel
// manager's storage, one sweep every WILN_BENCH_MEM_STEP m (default 2), RS-32 geometry at a quarter of its azimuth
// resolution (0.8°: ≈ 14 000 points per sweep, so that 10 km take minutes). Prints RSS, peak RSS, local-map
// points, loaded cells and database size every 500 m.
void BM_Memory10km(benchmark::State& state) {
  const double km = std::getenv("WILN_BENCH_KM") ? std::atof(std::getenv("WILN_BENCH_KM")) : 10.0;
  const double step = std::getenv("WILN_BENCH_MEM_STEP") ? std::atof(std::getenv("WILN_BENCH_MEM_STEP")) : 2.0;
  const std::filesystem::path db = std::filesystem::temp_directory_path() /
                                   ("wiln_bench_memory_" + std::to_string(::getpid()) + ".db");
  for (auto _ : state) {
    std::filesystem::remove(db);
    {
      store::MapDatabase d(db, store::MapDatabase::Access::ReadWrite);
      d.create_map("forest", store::MapMetadata{});
    }
    MappingConfig cfg = forest_config();
    double peak_1km = 0, peak_end = 0, rss_end = 0, max_local = 0;
    std::vector<double> update_ms;
    std::mt19937_64 rng(5);
    reset_peak_rss();
    std::printf("%8s %9s %9s %12s %7s %9s %8s\n", "km", "rss_MiB", "peak_MiB", "local_pts", "cells", "db_MiB", "upd_ms");
    {
      Mapper mapper(cfg, std::make_shared<DatabaseCellStorage>(db, "forest", true), MapMode::Teach);
      double next_report = 0.5;
      std::int64_t sweeps = 0;
      for (double s = 0; s <= km * 1000.0 + 1e-9; s += step) {
        const Isometry3 T = SyntheticForest::sensor_pose(s);
        const PointCloud scan = SyntheticForest::sweep(T, 0.8 * M_PI / 180.0, cfg.sensor_range, rng);
        const MapUpdateStats st = mapper.update(scan, T);
        update_ms.push_back(st.cpu_ms);
        ++sweeps;
        max_local = std::max(max_local, static_cast<double>(st.map_points));
        const double at = s / 1000.0;
        if (at + 1e-9 >= next_report) {
          const double peak = peak_rss_mib();
          if (std::abs(at - 1.0) < step / 2000.0 + 1e-9 || (peak_1km == 0 && at >= 1.0)) peak_1km = peak;
          std::printf("%8.1f %9.1f %9.1f %12lld %7zu %9.1f %8.1f\n", at, rss_mib(), peak,
                      static_cast<long long>(st.map_points), mapper.loaded_cells(),
                      static_cast<double>(file_bytes(db)) / (1024.0 * 1024.0),
                      percentile(std::vector<double>(update_ms.end() - std::min<std::ptrdiff_t>(
                                                          static_cast<std::ptrdiff_t>(update_ms.size()), 100),
                                                      update_ms.end()),
                                 0.5));
          std::fflush(stdout);
          next_report += 0.5;
        }
      }
      mapper.flush();
      peak_end = peak_rss_mib();
      rss_end = rss_mib();
      state.counters["sweeps"] = static_cast<double>(sweeps);
    }
    const double bytes = static_cast<double>(file_bytes(db));
    state.counters["km"] = km;
    state.counters["peak_rss_1km_MiB"] = peak_1km;
    state.counters["peak_rss_end_MiB"] = peak_end;
    state.counters["peak_ratio"] = peak_1km > 0 ? peak_end / peak_1km : 0;
    state.counters["rss_end_MiB"] = rss_end;
    state.counters["max_local_points"] = max_local;
    state.counters["db_MiB_per_km"] = km > 0 ? bytes / (1024.0 * 1024.0) / km : 0;
    state.counters["median_update_cpu_ms"] = percentile(update_ms, 0.5);
    std::filesystem::remove(db);
    std::filesystem::remove(db.string() + "-wal");
    std::filesystem::remove(db.string() + "-shm");
  }
}

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}

}  // namespace

// WILN_BENCH_THREADS: the thread counts of BM_MapUpdateForest, comma-separated (default "1,2"; each continues the
// drive where the previous stopped); WILN_BENCH_ITERS: measured sweeps per thread count (default 200).
int main(int argc, char** argv) {
  std::vector<int> threads;
  {
    const char* v = std::getenv("WILN_BENCH_THREADS");
    std::string list = v && *v ? v : "1,2";
    std::size_t pos = 0;
    while (pos <= list.size()) {
      const std::size_t comma = std::min(list.find(',', pos), list.size());
      const int t = std::atoi(list.substr(pos, comma - pos).c_str());
      if (t > 0) threads.push_back(t);
      pos = comma + 1;
    }
    if (threads.empty()) threads.push_back(1);
  }
  const int iters = std::max(1, env_int("WILN_BENCH_ITERS", 200));
  for (const int t : threads)
    benchmark::RegisterBenchmark("BM_MapUpdateForest", BM_MapUpdateForest)
        ->Arg(t)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(iters);
  benchmark::RegisterBenchmark("BM_Memory10km", BM_Memory10km)->Unit(benchmark::kSecond)->Iterations(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

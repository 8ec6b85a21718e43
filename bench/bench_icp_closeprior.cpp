// The teach/repeat registration case of issue 6, in the simulated boreal forest (src/wiln/sim, seed 7):
// every RS-32 sweep (10 Hz) is registered by the Table 1 chain (config/wiln.yaml `registration:`, reading
// filters included) against a local map, from a prior a few cm / < 1° off (IMU + wheel odometry between
// two sweeps). Targets, one core: repeat ≤ 20 ms median per sweep, teach ≤ 50 ms (≈ 20 ms of which is the map
// update, not measured here). Results: BENCHMARKS.md ("Registration in the simulated forest").
//
// The map is made as the mapper makes it (report §3.3, ALGORITHMS.md §3): ground-truth-posed sweeps, each
// through the Table 1 reading filters, appended point by point only where no map point lies within
// ρ = 0.1 m; normals from the n_n = 15 nearest map points, oriented toward the sensor that saw the point;
// cropped to the voxel manager's local window (ALGORITHMS.md §5: 20 m cells, r = 80 m, 2 cells of margin).
//  - repeat: teach sweeps every WILN_BENCH_MAP_STEP metres (default 1.0) along 300 m of path A; repeat
//    sweeps from poses 0.3 m beside the taught path, between teach poses, with another noise seed;
//  - teach: the map of the sweeps up to the current pose; the reading is one of the next 8 sweeps (the map
//    being rebuilt in the background lags by up to ~1 s).
//   ./build/bench/bench_icp_closeprior --benchmark_counters_tabular=true
// Building a case takes 10–25 s (world, Embree scene, ~500 sweeps, normals); WILN_BENCH_CACHE=DIR keeps
// the built cases there (raw binary) for the next runs.
// Counters (per-sweep medians): cpu_ms = this thread's CPU time for register_reading (what one core spends;
// robust to the load of a shared machine), ms / ms_max = wall time; filt, match1 (first matcher pass),
// matchN (later passes), outl, minim = stages in CPU ms (wall-clock stage shares × cpu_ms); iterations,
// error vs ground truth, prior error, filtered reading points, share of matcher queries answered by reuse.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "wiln/core/config.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/registration/icp.hpp"
#include "wiln/registration/kdtree.hpp"
#include "wiln/registration/reference.hpp"
#include "wiln/registration/surface_normals.hpp"
#include "wiln/sim/lidar.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/sim/world.hpp"

using namespace wiln;
using namespace wiln::registration;

namespace {

constexpr double kRho = 0.1;            // Table 1, large-scale mapping ρ
constexpr double kCell = 20.0;          // v_s
constexpr double kRange = 80.0;         // r
constexpr double kArc0 = 620.0;         // path A, metres from the garage: deep woods after the junction

double env_number(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v ? std::atof(v) : fallback;
}

const sim::World& world() {
  static const sim::World w = sim::generate_world(sim::WorldConfig{}, 7);
  return w;
}
const sim::Scene& scene() {
  static const sim::Scene s(world());
  return s;
}

Eigen::Matrix<double, 6, 1> body_box() {
  Eigen::Matrix<double, 6, 1> b;
  b << -1.065, -0.76, 0, 1.065, 0.76, 0.85;
  return b;
}

// world ← base_link on path A at arc `a`, `lateral` metres to the left, standing on the terrain (roll and
// pitch from the ground heights under the tracks).
Isometry3 base_pose(double a, double lateral) {
  const sim::World& w = world();
  const sim::Path& p = w.paths.a;
  const double yaw = p.heading_at(a);
  const Eigen::Vector2d f(std::cos(yaw), std::sin(yaw)), l(-f.y(), f.x());
  const Eigen::Vector2d q = p.at(a) + lateral * l;
  const double z = w.ground_height(q);
  const double pitch = -std::atan2(w.ground_height(q + 0.9 * f) - w.ground_height(q - 0.9 * f), 1.8);
  const double roll = std::atan2(w.ground_height(q + 0.7 * l) - w.ground_height(q - 0.7 * l), 1.4);
  return from_xyz_rpy(q.x(), q.y(), z, roll, pitch, yaw);
}

// ρ-spaced accumulation: a point is appended only when no map point lies within ρ. Cells of 2ρ, so the
// ρ-ball of a point touches at most 2 cells per axis.
class RhoMap {
 public:
  explicit RhoMap(double rho) : rho_(static_cast<float>(rho)), inv_cell_(static_cast<float>(0.5 / rho)) {}
  bool try_add(const Eigen::Vector3f& p, const Eigen::Vector3f& sensor) {
    const Eigen::Vector3f lo = (p.array() - rho_) * inv_cell_, hi = (p.array() + rho_) * inv_cell_;
    const Eigen::Vector3i a = lo.array().floor().cast<int>(), b = hi.array().floor().cast<int>();
    const float r2 = rho_ * rho_;
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) {
          auto it = head_.find(key(x, y, z));
          if (it == head_.end()) continue;
          for (std::uint32_t i = it->second; i != kNone; i = next_[i])
            if ((points_[i] - p).squaredNorm() < r2) return false;
        }
    const Eigen::Vector3i c = (p * inv_cell_).array().floor().cast<int>();
    auto [it, inserted] = head_.try_emplace(key(c.x(), c.y(), c.z()), kNone);
    next_.push_back(it->second);
    it->second = static_cast<std::uint32_t>(points_.size());
    points_.push_back(p);
    view_.push_back((sensor - p).normalized());
    return true;
  }
  std::size_t size() const { return points_.size(); }
  // The points inside an axis-aligned window, with their observation directions.
  PointCloud cloud(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const {
    std::vector<std::uint32_t> keep;
    for (std::uint32_t i = 0; i < points_.size(); ++i) {
      const Eigen::Vector3d p = points_[i].cast<double>();
      if ((p.array() >= lo.array()).all() && (p.array() < hi.array()).all()) keep.push_back(i);
    }
    PointCloud c(static_cast<Eigen::Index>(keep.size()));
    Eigen::MatrixXf& v = c.add_descriptor(descriptor::kObservationDirection, 3, 0.0f, true);
    for (std::size_t j = 0; j < keep.size(); ++j) {
      c.point(static_cast<Eigen::Index>(j)) = points_[keep[j]];
      v.col(static_cast<Eigen::Index>(j)) = view_[keep[j]];
    }
    return c;
  }

 private:
  static constexpr std::uint32_t kNone = 0xFFFFFFFFu;
  static std::uint64_t key(int x, int y, int z) {
    auto u = [](int v) { return static_cast<std::uint64_t>(static_cast<std::uint32_t>(v + (1 << 20)) & 0x1FFFFF); };
    return (u(x) << 42) | (u(y) << 21) | u(z);
  }
  float rho_, inv_cell_;
  std::unordered_map<std::uint64_t, std::uint32_t> head_;
  std::vector<std::uint32_t> next_;
  std::vector<Eigen::Vector3f> points_, view_;
};

// The voxel manager's local window around the sensor (ALGORITHMS.md §5), per axis.
std::pair<Eigen::Vector3d, Eigen::Vector3d> local_window(const Eigen::Vector3d& sensor) {
  Eigen::Vector3d lo, hi;
  for (int d = 0; d < 3; ++d) {
    const double inf = std::ceil((sensor(d) - kRange) / kCell - 1) - 2, sup = std::floor((sensor(d) + kRange) / kCell) + 2;
    lo(d) = inf * kCell;
    hi(d) = (sup + 1) * kCell;
  }
  return {lo, hi};
}

IcpConfig shipped_chain() {
  const auto doc = config::Document::load(std::string(WILN_SOURCE_DIR) + "/config/wiln.yaml");
  return read_icp_config(doc.section("registration"));
}

struct Sweep {
  PointCloud cloud;  // lidar frame, as the deskewer outputs it
  Isometry3 truth;   // world ← lidar
  Isometry3 prior;   // truth with a typical IMU + wheel-odometry error
};

struct Case {
  PointCloud map;  // world frame, with normals (n_n = 15) and observation directions
  std::size_t accumulated = 0;
  double build_s = 0;
  std::vector<Sweep> sweeps;
};

// The prior error between two sweeps: 2–5 cm in a random direction, yaw ±(0.2–1)°, roll/pitch ±0.1°
// (Madgwick tilt).
Isometry3 perturb(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1), mag(0.02, 0.05), yawmag(0.2, 1.0);
  Eigen::Vector3d dir(u(rng), u(rng), 0.3 * u(rng));
  dir.normalize();
  const Eigen::Vector3d t = mag(rng) * dir;
  const double yaw = (u(rng) < 0 ? -1 : 1) * yawmag(rng) * M_PI / 180;
  return from_xyz_rpy(t.x(), t.y(), t.z(), 0.1 * u(rng) * M_PI / 180, 0.1 * u(rng) * M_PI / 180, yaw);
}

// Raw binary cache of a built case (same machine, same build: no portability needed).
template <class T>
void put(std::ofstream& o, const T* p, std::size_t n) {
  o.write(reinterpret_cast<const char*>(p), static_cast<std::streamsize>(n * sizeof(T)));
}
template <class T>
void get(std::ifstream& i, T* p, std::size_t n) {
  i.read(reinterpret_cast<char*>(p), static_cast<std::streamsize>(n * sizeof(T)));
}
constexpr std::string_view kMapDescriptors[] = {descriptor::kNormals, descriptor::kNormalValid, descriptor::kObservationDirection};
constexpr std::string_view kSweepDescriptors[] = {descriptor::kTime, descriptor::kRing, descriptor::kIntensity};

void put_cloud(std::ofstream& o, const PointCloud& c, std::span<const std::string_view> names) {
  const std::int64_t n = c.size();
  put(o, &n, 1);
  put(o, c.points().data(), static_cast<std::size_t>(3 * n));
  for (auto name : names) {
    const Eigen::MatrixXf& d = c.descriptor(name);
    const std::int64_t dim = d.rows();
    put(o, &dim, 1);
    put(o, d.data(), static_cast<std::size_t>(dim * n));
  }
}
PointCloud get_cloud(std::ifstream& i, std::span<const std::string_view> names) {
  std::int64_t n = 0;
  get(i, &n, 1);
  if (!i || n < 0 || n > 100'000'000) throw std::runtime_error("bad cache");
  PointCloud c(n);
  get(i, c.points().data(), static_cast<std::size_t>(3 * n));
  for (auto name : names) {
    std::int64_t dim = 0;
    get(i, &dim, 1);
    if (!i || dim < 1 || dim > 3) throw std::runtime_error("bad cache");
    Eigen::MatrixXf& d = c.add_descriptor(name, static_cast<int>(dim), 0.0f, dim == 3);
    get(i, d.data(), static_cast<std::size_t>(dim * n));
  }
  return c;
}

Case make_case(bool teach);

Case cached_case(bool teach) {
  const char* dir = std::getenv("WILN_BENCH_CACHE");
  if (!dir) return make_case(teach);
  const auto path = std::filesystem::path(dir) / ("icp_closeprior_v1_" + std::string(teach ? "teach" : "repeat") + "_" +
                                                  std::to_string(env_number("WILN_BENCH_MAP_STEP", 1.0)) + ".bin");
  if (std::filesystem::exists(path)) {
    std::ifstream i(path, std::ios::binary);
    Case c;
    c.map = get_cloud(i, kMapDescriptors);
    std::int64_t n = 0;
    get(i, &n, 1);
    for (std::int64_t k = 0; k < n; ++k) {
      Sweep s;
      s.cloud = get_cloud(i, kSweepDescriptors);
      get(i, s.truth.matrix().data(), 16);
      get(i, s.prior.matrix().data(), 16);
      c.sweeps.push_back(std::move(s));
    }
    if (i) {
      std::fprintf(stderr, "[%s] map from %s: %lld points\n", teach ? "teach" : "repeat", path.c_str(),
                   static_cast<long long>(c.map.size()));
      return c;
    }
  }
  Case c = make_case(teach);
  std::filesystem::create_directories(dir);
  const auto tmp = path.string() + ".tmp";
  {
    std::ofstream o(tmp, std::ios::binary);
    put_cloud(o, c.map, kMapDescriptors);
    const std::int64_t n = static_cast<std::int64_t>(c.sweeps.size());
    put(o, &n, 1);
    for (const Sweep& s : c.sweeps) {
      put_cloud(o, s.cloud, kSweepDescriptors);
      put(o, s.truth.matrix().data(), 16);
      put(o, s.prior.matrix().data(), 16);
    }
  }
  std::filesystem::rename(tmp, path);
  return c;
}

Case make_case(bool teach) {
  const auto t0 = std::chrono::steady_clock::now();
  Case c;
  sim::Lidar teach_lidar(sim::LidarConfig{}, 11, body_box()), repeat_lidar(sim::LidarConfig{}, 29, body_box());
  const IcpConfig chain = shipped_chain();
  const double step = env_number("WILN_BENCH_MAP_STEP", 1.0);
  RhoMap map(kRho);
  auto add_sweep = [&](double a) {
    const Isometry3 base = base_pose(a, 0.0);
    PointCloud s = teach_lidar.sweep(scene(), 0, [&](double) { return base; });
    apply_filters(chain.reading_filters, s);
    const Isometry3 T = base * teach_lidar.extrinsic();
    const Eigen::Vector3f o = T.translation().cast<float>();
    for (Eigen::Index i = 0; i < s.size(); ++i) map.try_add((T * s.point(i).cast<double>()).cast<float>(), o);
  };
  std::mt19937_64 rng(teach ? 5 : 3);
  Eigen::Vector3d centre;
  if (teach) {
    for (double a = kArc0 - 200; a <= kArc0 + 1e-9; a += step) add_sweep(a);
    for (int j = 1; j <= 8; ++j) {
      const double a = kArc0 + 0.125 * j;  // the next sweeps at 1.25 m/s
      const Isometry3 base = base_pose(a, 0.0);
      Sweep sw;
      sw.cloud = teach_lidar.sweep(scene(), 0, [&](double) { return base; });
      sw.truth = base * teach_lidar.extrinsic();
      sw.prior = sw.truth * perturb(rng);
      c.sweeps.push_back(std::move(sw));
    }
    centre = c.sweeps.front().truth.translation();
  } else {
    for (double a = kArc0 - 150; a <= kArc0 + 150 + 1e-9; a += step) add_sweep(a);
    for (int j = 0; j < 12; ++j) {
      const double a = kArc0 - 16 + 2.7 * j + 0.37;  // between teach poses
      const Isometry3 base = base_pose(a, j % 2 ? 0.3 : -0.3);
      Sweep sw;
      sw.cloud = repeat_lidar.sweep(scene(), 0, [&](double) { return base; });
      sw.truth = base * repeat_lidar.extrinsic();
      sw.prior = sw.truth * perturb(rng);
      c.sweeps.push_back(std::move(sw));
    }
    centre = base_pose(kArc0, 0).translation();
  }
  c.accumulated = map.size();
  const auto [lo, hi] = local_window(centre);
  c.map = map.cloud(lo, hi);
  {
    KdTree tree(c.map.points());
    SurfaceNormalOptions so;
    so.knn = chain.reference.normals.knn;
    compute_surface_normals(c.map, tree, so);
  }
  c.build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "[%s] map: %zu points accumulated, %lld in the local window, built in %.1f s\n",
               teach ? "teach" : "repeat", c.accumulated, static_cast<long long>(c.map.size()), c.build_s);
  return c;
}

const Case& repeat_case() {
  static const Case c = cached_case(false);
  return c;
}
const Case& teach_case() {
  static const Case c = cached_case(true);
  return c;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Registers every sweep of the case `rounds` times on one core; counters are per-sweep medians.
void run_case(benchmark::State& state, const Case& c, const IcpConfig& cfg) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const auto ref = std::make_shared<const Reference>(PointCloud(c.map), cfg.reference, true);
  Icp icp(cfg);
  icp.set_reference(ref);
  std::vector<double> cpu, total, filters, first, match, outlier, minimizer, iters, err_cm, err_deg, prior_cm, points, reuse;
  for (auto _ : state) {
    for (const Sweep& s : c.sweeps) {
      timespec c0{}, c1{};
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
      const IcpResult r = icp.register_reading(s.cloud, s.prior);
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
      cpu.push_back((c1.tv_sec - c0.tv_sec) * 1e3 + (c1.tv_nsec - c0.tv_nsec) * 1e-6);
      if (!r.usable()) {
        state.SkipWithError(("registration failed: " + r.message).c_str());
        return;
      }
#ifndef WILN_BENCH_BASELINE  // the registration before issue 6 had no stage timings
      // Stages are timed on the wall clock; on a loaded machine they are scaled to this thread's CPU time
      // (the share of each stage in the wall time, times the CPU time).
      const double scale = cpu.back() / std::max(1e-9, r.timing.total);
      total.push_back(r.timing.total);
      filters.push_back(r.timing.filters * scale);
      first.push_back(r.timing.first_match * scale);
      match.push_back(r.timing.match * scale);
      outlier.push_back(r.timing.outlier * scale);
      minimizer.push_back(r.timing.minimizer * scale);
#else
      total.push_back(r.time_ms);
#endif
      iters.push_back(r.iterations);
      const PoseError e = pose_error(r.transform, s.truth), p = pose_error(s.prior, s.truth);
      err_cm.push_back(e.translation * 100);
      err_deg.push_back(e.rotation * 180 / M_PI);
      prior_cm.push_back(p.translation * 100);
      points.push_back(static_cast<double>(r.reading_points));
      reuse.push_back(100.0 * static_cast<double>(r.kd_reused) /
                      static_cast<double>(std::max<std::int64_t>(1, r.kd_reused + r.kd_searches)));
    }
  }
  state.counters["ms"] = median(total);
  state.counters["cpu_ms"] = median(cpu);
  state.counters["ms_max"] = *std::max_element(total.begin(), total.end());
#ifndef WILN_BENCH_BASELINE
  state.counters["filt"] = median(filters);
  state.counters["match1"] = median(first);
  state.counters["matchN"] = median(match);
  state.counters["outl"] = median(outlier);
  state.counters["minim"] = median(minimizer);
#endif
  state.counters["iters"] = median(iters);
  state.counters["err_cm"] = median(err_cm);
  state.counters["err_cm_max"] = *std::max_element(err_cm.begin(), err_cm.end());
  state.counters["err_deg"] = median(err_deg);
  state.counters["prior_cm"] = median(prior_cm);
  state.counters["pts"] = median(points);
  state.counters["reuse_%"] = median(reuse);
  state.counters["map_pts"] = static_cast<double>(c.map.size());
}

void BM_Repeat(benchmark::State& s) { run_case(s, repeat_case(), shipped_chain()); }
void BM_Teach(benchmark::State& s) { run_case(s, teach_case(), shipped_chain()); }
void BM_Repeat_noReuse(benchmark::State& s) {
  IcpConfig cfg = shipped_chain();
  cfg.matcher.reuse_neighbours = false;
  run_case(s, repeat_case(), cfg);
}

// Reference preparation for the local map (normals already there): the background rebuild of teach.
void BM_ReferenceBuild(benchmark::State& state) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const Case& c = repeat_case();
  const IcpConfig cfg = shipped_chain();
  double prep = 0;
  for (auto _ : state) {
    Reference ref(PointCloud(c.map), cfg.reference, true);
    prep = ref.preparation_ms();
    benchmark::DoNotOptimize(ref.size());
  }
  state.counters["prep_ms"] = prep;
  state.counters["map_pts"] = static_cast<double>(c.map.size());
}

// The kernel on the local map: k = 7 queries of one filtered sweep at its true pose (sweep order), exact
// and ε = 1. Arg: ε×10.
void BM_MapKnn(benchmark::State& state) {
  const Case& c = repeat_case();
  const float eps = static_cast<float>(state.range(0)) / 10.0f;
  static const auto ref = std::make_unique<Reference>(PointCloud(c.map), ReferenceOptions{}, true);
  PointCloud reading = c.sweeps[0].cloud;
  apply_filters(shipped_chain().reading_filters, reading);
  Isometry3 T = c.sweeps[0].truth;
  T.translation() -= ref->mean();
  const Eigen::Matrix3Xf q = (T.linear().cast<float>() * reading.points()).colwise() + T.translation().cast<float>();
  constexpr int k = 7;
  std::uint32_t idx[k];
  float d2[k];
  Eigen::Index i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ref->tree().knn(q.col(i).data(), k, 2.0f, eps, idx, d2));
    if (++i == q.cols()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

BENCHMARK(BM_MapKnn)->Arg(0)->Arg(10)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Repeat)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_Repeat_noReuse)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_Teach)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_ReferenceBuild)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

BENCHMARK_MAIN();

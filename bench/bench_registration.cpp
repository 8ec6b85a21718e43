// Registration benchmarks on the real small_gicp pair (../shared/data/small_gicp): kd-tree kernel, reference
// preparation, and whole registrations (preparation + ICP) with 1 and 2 threads. Results: BENCHMARKS.md.
//   ./build/bench/bench_registration --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>

#include "wiln/core/config.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/registration/icp.hpp"
#include "wiln/registration/kdtree.hpp"
#include "wiln/registration/standalone.hpp"

using namespace wiln;
using namespace wiln::registration;

namespace {

std::filesystem::path data_dir() {
  if (const char* d = std::getenv("WILN_DATA_DIR")) return d;
  return std::filesystem::path(WILN_SOURCE_DIR).parent_path() / "shared" / "data";
}

struct Pair {
  PointCloud source, target;
  Isometry3 truth;
  bool ok = false;
};

const Pair& pair() {
  static Pair p = [] {
    Pair q;
    const auto dir = data_dir() / "small_gicp";
    if (!std::filesystem::exists(dir / "source.ply")) return q;
    q.source = io::read_cloud(dir / "source.ply");
    q.target = io::read_cloud(dir / "target.ply");
    q.truth = read_matrix_file((dir / "T_target_source.txt").string());
    q.ok = true;
    return q;
  }();
  return p;
}

// A registration chain for the side-by-side comparisons: no lidar-frame reading filters (the pair is not
// from a robot with Table 1's body boxes), point-to-plane.
IcpConfig chain(int knn, int normal_knn, double trimmed, bool four_dof, bool reuse = true) {
  IcpConfig c;
  c.reading_filters.clear();
  c.matcher.knn = knn;
  c.matcher.reuse_neighbours = reuse;
  c.reference.normals.knn = normal_knn;
  c.trimmed_ratio = trimmed;
  c.error_minimizer.force_4dof = four_dof;
  return c;
}

StandaloneConfig shipped() {
  const auto doc = config::Document::load(std::string(WILN_SOURCE_DIR) + "/config/wiln.yaml");
  return read_standalone_config(doc.section("registration"), doc.section("register"));
}

void report(benchmark::State& state, const IcpResult& r, double prep_ms, double reg_ms) {
  const PoseError e = pose_error(r.transform, pair().truth);
  state.counters["err_cm"] = e.translation * 100;
  state.counters["err_deg"] = e.rotation * 180 / M_PI;
  state.counters["iters"] = r.iterations;
  state.counters["prep_ms"] = prep_ms;
  state.counters["icp_ms"] = reg_ms;
  state.counters["reuse_%"] = 100.0 * static_cast<double>(r.kd_reused) / static_cast<double>(std::max<std::int64_t>(1, r.kd_reused + r.kd_searches));
}

// Whole registration: reference preparation (normals + kd-tree) + ICP, from identity. Arg 0: threads.
void run_pair(benchmark::State& state, const IcpConfig& cfg, double voxel) {
  if (!pair().ok) {
    state.SkipWithError("small_gicp data not found (set WILN_DATA_DIR)");
    return;
  }
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
  PointCloud source = pair().source, target = pair().target;
  if (voxel > 0) {
    VoxelGridFilter(voxel).apply(source);
    VoxelGridFilter(voxel).apply(target);
  }
  IcpResult r;
  double prep = 0, reg = 0;
  for (auto _ : state) {
    Icp icp(cfg);
    auto t0 = std::chrono::steady_clock::now();
    icp.set_reference(target);
    auto t1 = std::chrono::steady_clock::now();
    r = icp.register_reading(source, Isometry3::Identity());
    auto t2 = std::chrono::steady_clock::now();
    prep = std::chrono::duration<double, std::milli>(t1 - t0).count();
    reg = std::chrono::duration<double, std::milli>(t2 - t1).count();
    benchmark::DoNotOptimize(r.transform);
  }
  state.counters["points"] = static_cast<double>(source.size());
  report(state, r, prep, reg);
}

void BM_PointToPlane_knn1(benchmark::State& s) { run_pair(s, chain(1, 10, 0.9, false), 0); }
void BM_PointToPlane_knn1_normals20(benchmark::State& s) { run_pair(s, chain(1, 20, 0.9, false), 0); }
void BM_PointToPlane_knn1_noReuse(benchmark::State& s) { run_pair(s, chain(1, 10, 0.9, false, false), 0); }
void BM_PointToPlane_knn1_voxel025(benchmark::State& s) { run_pair(s, chain(1, 10, 0.9, false), 0.25); }
// Table 1 matcher and normals (knn 7, n_n 15) at a trimmed ratio that converges from identity.
void BM_Table1Matcher_knn7_trim09(benchmark::State& s) { run_pair(s, chain(7, 15, 0.9, false), 0); }
void BM_Table1Matcher_knn7_trim09_noReuse(benchmark::State& s) { run_pair(s, chain(7, 15, 0.9, false, false), 0); }
void BM_Table1Matcher_knn7_voxel025(benchmark::State& s) { run_pair(s, chain(7, 15, 0.9, false), 0.25); }

// The shipped configuration end to end (Table 1 chain with its reading filters, after the coarse stage).
void BM_ShippedStandalone(benchmark::State& state) {
  if (!pair().ok) {
    state.SkipWithError("small_gicp data not found");
    return;
  }
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
  const StandaloneConfig cfg = shipped();
  StandaloneResult r;
  double prep = 0;
  for (auto _ : state) {
    StandaloneRegistration reg(cfg);
    auto t0 = std::chrono::steady_clock::now();
    reg.set_reference(pair().target);
    prep = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    r = reg.register_reading(pair().source, Isometry3::Identity());
  }
  report(state, r.final_stage, prep, r.time_ms);
  state.counters["iters"] = r.total_iterations;
}

// The teach/repeat situation: a prior within a few cm, the Table 1 chain alone, reference prepared once.
void close_prior(benchmark::State& state, bool reuse) {
  if (!pair().ok) {
    state.SkipWithError("small_gicp data not found");
    return;
  }
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(state.range(0)));
  IcpConfig cfg = shipped().chain;
  cfg.matcher.reuse_neighbours = reuse;
  Icp icp(cfg);
  icp.set_reference(pair().target);
  const Isometry3 prior = pair().truth * from_xyz_rpy(0.03, -0.02, 0.01, 0, 0, 0.005);
  IcpResult r;
  for (auto _ : state) {
    r = icp.register_reading(pair().source, prior);
    benchmark::DoNotOptimize(r.transform);
  }
  report(state, r, 0, r.time_ms);
}
void BM_Table1Chain_closePrior(benchmark::State& s) { close_prior(s, true); }
void BM_Table1Chain_closePrior_noReuse(benchmark::State& s) { close_prior(s, false); }

// The kernel: kNN queries in the 64k-point target tree (one thread). Args: k, ε×10.
void BM_KdTreeQuery(benchmark::State& state) {
  if (!pair().ok) {
    state.SkipWithError("small_gicp data not found");
    return;
  }
  const int k = static_cast<int>(state.range(0));
  const float eps = static_cast<float>(state.range(1)) / 10.0f;
  static const Eigen::Matrix3Xf pts = pair().target.points();
  static const KdTree tree(pts);
  const Eigen::Matrix3Xf& q = pair().source.points();
  std::vector<std::uint32_t> idx(static_cast<size_t>(k));
  std::vector<float> d2(static_cast<size_t>(k));
  Eigen::Index i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tree.knn(q.col(i).data(), k, 2.0f, eps, idx.data(), d2.data()));
    if (++i == q.cols()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_KdTreeBuild(benchmark::State& state) {
  if (!pair().ok) {
    state.SkipWithError("small_gicp data not found");
    return;
  }
  const Eigen::Matrix3Xf pts = pair().target.points();
  for (auto _ : state) {
    KdTree tree(pts);
    benchmark::DoNotOptimize(tree.size());
  }
}

}  // namespace

#define WILN_PAIR_BENCH(fn) BENCHMARK(fn)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime()
WILN_PAIR_BENCH(BM_PointToPlane_knn1);
WILN_PAIR_BENCH(BM_PointToPlane_knn1_normals20);
WILN_PAIR_BENCH(BM_PointToPlane_knn1_noReuse);
WILN_PAIR_BENCH(BM_PointToPlane_knn1_voxel025);
WILN_PAIR_BENCH(BM_Table1Matcher_knn7_trim09);
WILN_PAIR_BENCH(BM_Table1Matcher_knn7_trim09_noReuse);
WILN_PAIR_BENCH(BM_Table1Matcher_knn7_voxel025);
WILN_PAIR_BENCH(BM_ShippedStandalone);
WILN_PAIR_BENCH(BM_Table1Chain_closePrior);
WILN_PAIR_BENCH(BM_Table1Chain_closePrior_noReuse);
BENCHMARK(BM_KdTreeQuery)->Args({1, 0})->Args({1, 10})->Args({7, 0})->Args({7, 10})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_KdTreeBuild)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();

// Path following and run analysis costs on report-sized inputs: a 1.5 km reference path at d_ref = 5 cm (path B,
// 30 000 poses), a repeat at 10 Hz, and a Fig. 11 of 14 runs × 16 000 sweeps (Table 2: 258 012 scans).
//   BM_ControllerUpdate     one OE step with the windowed projection (what runs per localized sweep)
//   BM_ProjectGlobal        the initialization's whole-path projection (the ratio shows what the window saves)
//   BM_ReferencePathBuild   ReferencePath from the trajectory (planar poses, arc length, curvature)
//   BM_RecorderAdd          one localized pose into the teach recorder
//   BM_CrossTrackSvg        the whole Fig. 11 (decimated to 2000 points per run)
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "wiln/analysis/cross_track_plot.hpp"
#include "wiln/control/oe_controller.hpp"
#include "wiln/control/reference_path_recorder.hpp"

using namespace wiln;
using namespace wiln::control;

namespace {
// A winding trail: heading is a sum of slow sines, 5 cm between poses.
ReferenceTrajectory trail(double length) {
  ReferenceTrajectory t;
  double x = 0, y = 0;
  const int n = static_cast<int>(length / 0.05);
  for (int i = 0; i <= n; ++i) {
    const double s = i * 0.05;
    const double h = 0.8 * std::sin(s / 40.0) + 0.5 * std::sin(s / 13.0 + 1.0);
    ReferencePose p;
    p.t = i * 0.05;
    p.pose = from_xyz_rpy(x, y, 0, 0, 0, h);
    t.push_back(p);
    x += 0.05 * std::cos(h);
    y += 0.05 * std::sin(h);
  }
  return t;
}

const ReferencePath& path_b() {
  static const ReferencePath p(trail(1500.0));
  return p;
}

// Robot poses along the path every 15 cm (10 Hz at 1.5 m/s), 10 cm to the left.
std::vector<Pose2D> repeat_poses(const ReferencePath& p) {
  std::vector<Pose2D> out;
  for (std::size_t i = 0; i < p.size(); i += 3) {
    const PathPose& q = p.poses()[i];
    out.push_back({q.x - 0.1 * std::sin(q.heading), q.y + 0.1 * std::cos(q.heading), q.heading});
  }
  return out;
}
}  // namespace

static void BM_ControllerUpdate(benchmark::State& state) {
  const ReferencePath& p = path_b();
  const auto poses = repeat_poses(p);
  OrthogonalExponentialController ctl(p);
  std::size_t k = 0;
  for (auto _ : state) {
    if (k == poses.size() - 20) {
      ctl.reset();
      k = 0;
    }
    benchmark::DoNotOptimize(ctl.update(poses[k++]));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ControllerUpdate);

static void BM_ProjectGlobal(benchmark::State& state) {
  const ReferencePath& p = path_b();
  const auto poses = repeat_poses(p);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.project_global(poses[k], 0.5));
    k = (k + 997) % poses.size();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ProjectGlobal)->Unit(benchmark::kMicrosecond);

static void BM_ReferencePathBuild(benchmark::State& state) {
  const ReferenceTrajectory t = trail(1500.0);
  for (auto _ : state) benchmark::DoNotOptimize(ReferencePath(t));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(t.size()));
}
BENCHMARK(BM_ReferencePathBuild)->Unit(benchmark::kMillisecond);

static void BM_RecorderAdd(benchmark::State& state) {
  const ReferenceTrajectory t = trail(1500.0);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0, 0.01);
  std::vector<Isometry3> poses;
  for (const auto& r : t) {
    Isometry3 p = r.pose;
    p.translation() += Eigen::Vector3d(noise(rng), noise(rng), 0);
    poses.push_back(p);
  }
  ReferencePathRecorder rec;
  std::size_t k = 0;
  double time = 0;
  for (auto _ : state) {
    if (k == poses.size()) {
      state.PauseTiming();
      rec.finish();
      k = 0;
      state.ResumeTiming();
    }
    rec.add(time += 0.01, poses[k++]);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RecorderAdd);

static void BM_CrossTrackSvg(benchmark::State& state) {
  std::vector<analysis::PlotRun> runs;
  std::mt19937_64 rng(2);
  std::exponential_distribution<double> err(12.0);
  for (int r = 0; r < 14; ++r) {
    analysis::PlotRun run;
    run.label = std::string("R").append(std::to_string(r + 1));
    run.path = std::string(1, static_cast<char>('A' + r % 3));
    for (int i = 0; i < 16000; ++i) {
      run.distance.push_back(1500.0 * i / 16000);
      run.cross_track.push_back(err(rng));
    }
    runs.push_back(std::move(run));
  }
  for (auto _ : state) benchmark::DoNotOptimize(analysis::cross_track_svg(runs));
  state.SetItemsProcessed(state.iterations() * 14 * 16000);
}
BENCHMARK(BM_CrossTrackSvg)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();

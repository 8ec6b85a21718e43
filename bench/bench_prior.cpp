// Localization prior benchmarks (issue 3 targets: Madgwick + odometry update ≤ 1 µs per IMU sample;
// deskewing a 57 600-point sweep ≤ 2 ms on one core).
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "wiln/prior/deskew.hpp"
#include "wiln/prior/madgwick.hpp"
#include "wiln/prior/prior_integrator.hpp"

using namespace wiln;
using namespace wiln::prior;

namespace {
// 100 Hz samples of a robot rocking and turning, with noise: every update takes the full correction path.
std::vector<ImuSample> imu_samples(std::size_t n) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<ImuSample> out(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = 0.01 * static_cast<double>(k);
    out[k].t = t;
    out[k].gyro = Eigen::Vector3d(0.1 * std::sin(t), 0.05 * std::cos(2 * t), 0.5) + Eigen::Vector3d::Constant(noise(rng));
    out[k].accel = Eigen::Vector3d(0.3 * std::sin(t), 0.2, 9.79) + Eigen::Vector3d::Constant(noise(rng));
  }
  return out;
}

void BM_MadgwickUpdate(benchmark::State& state) {
  const auto samples = imu_samples(100000);
  MadgwickFilter f;
  f.initialize(Eigen::Quaterniond::Identity(), -0.01);
  std::size_t i = 0;
  double offset = 0;
  for (auto _ : state) {
    ImuSample s = samples[i];
    s.t += offset;
    benchmark::DoNotOptimize(f.update(s));
    if (++i == samples.size()) i = 0, offset += 1000.0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_MadgwickUpdate);

// Madgwick + centripetal compensation + odometry + trajectory push: the whole per-IMU-sample cost.
void BM_PriorIntegratorUpdate(benchmark::State& state) {
  const auto samples = imu_samples(100000);
  IntegratorOptions o;
  o.trajectory.max_duration = 10.0;  // online: bounded history
  PriorIntegrator integ(o);
  double offset = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    ImuSample s = samples[i];
    s.t += offset;
    if (i % 15 == 0) integ.add_wheels({s.t, 0.9, 1.1});  // ≈ 6.5 Hz wheels, as in BorealTC
    benchmark::DoNotOptimize(integ.add_imu(s));
    if (++i == samples.size()) i = 0, offset += 1000.0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PriorIntegratorUpdate);

// A 57 600-point sweep (32 beams × 1 800 columns, 10 Hz), Ouster-style integer-ns "t", on a robot turning
// at 1 rad/s and 1 m/s; Deskewer::apply including the time-field detection.
void BM_Deskew57600(benchmark::State& state) {
  TrajectoryBuffer traj;
  for (int k = 0; k <= 300; ++k) {
    const double t = k * 0.01;
    traj.push(t, from_xyz_rpy(std::sin(t), 1 - std::cos(t), 0, 0, 0, t));
  }
  const int cols = 1800, rows = 32;
  PointCloud sweep(cols * rows);
  auto& tt = sweep.add_descriptor("t", 1);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> range(1.0f, 80.0f);
  for (int c = 0, i = 0; c < cols; ++c)
    for (int r = 0; r < rows; ++r, ++i) {
      const double az = 2 * M_PI * c / cols, el = (-16.0 + r) * M_PI / 180.0;
      const float d = range(rng);
      sweep.point(i) = d * Eigen::Vector3f(float(std::cos(el) * std::cos(az)), float(std::cos(el) * std::sin(az)), float(std::sin(el)));
      tt(0, i) = static_cast<float>(std::llround(0.1e9 * c / cols));
    }
  sweep.stamp = 1.0;
  Deskewer dk;
  PointCloud work = sweep;
  for (auto _ : state) {
    state.PauseTiming();
    work.points() = sweep.points();
    work.stamp = sweep.stamp;
    state.ResumeTiming();
    benchmark::DoNotOptimize(dk.apply(work, traj));
  }
  state.SetItemsProcessed(state.iterations() * sweep.size());
}
BENCHMARK(BM_Deskew57600)->Unit(benchmark::kMicrosecond);
}  // namespace

BENCHMARK_MAIN();

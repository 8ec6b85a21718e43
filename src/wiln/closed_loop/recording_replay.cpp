#include "wiln/closed_loop/recording_replay.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <fstream>
#include <sstream>
#include <vector>

#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/core/io/tum.hpp"
#include "wiln/prior/sample_csv.hpp"
#include "wiln/sim/run_reader.hpp"

namespace wiln::closed_loop {

teach_repeat::PipelineConfig with_robot_geometry(teach_repeat::PipelineConfig p, const Isometry3& base_lidar,
                                                 const Isometry3& base_imu, double track_width) {
  p.localizer.prior.robot_to_lidar = base_lidar;
  p.localizer.prior.integrator.robot_to_imu = base_imu;
  p.localizer.prior.integrator.odometry.track_width = track_width;
  return p;
}

void replay_recording(const std::filesystem::path& run, Replay& replay, const Progress& progress) {
  const sim::RunManifest m = sim::read_run_manifest(run);
  if (!m.sweeps_written)
    throw FileError::whole(run.string(), "the recording has no lidar sweeps (recorded with --no-sweeps)");
  const auto imu = prior::read_imu_csv(run / "imu.csv");
  const auto wheels = prior::read_wheels_csv(run / "wheels.csv").wheels;
  const auto truth = io::read_tum(run / "ground_truth.tum");
  const auto sweeps = sim::read_sweep_index(run / "sweeps.csv");

  std::size_t i = 0, w = 0, g = 0;
  // Everything recorded up to time t, IMU and wheels interleaved (a wheel sample before the IMU sample of its
  // time, as the prior wants), ground truth alongside.
  auto feed_until = [&](double t) {
    while (i < imu.size() && imu[i].t <= t) {
      while (w < wheels.size() && wheels[w].t <= imu[i].t) replay.add_wheels(wheels[w++]);
      while (g < truth.size() && truth[g].t <= imu[i].t) replay.add_truth(truth[g].t, truth[g].pose), ++g;
      replay.add_imu(imu[i++]);
    }
    while (w < wheels.size() && wheels[w].t <= t) replay.add_wheels(wheels[w++]);
    while (g < truth.size() && truth[g].t <= t) replay.add_truth(truth[g].t, truth[g].pose), ++g;
  };
  constexpr double kLatency = 0.15;  // a sweep (0.1 s) is stored after its end, with the sensors' data up to then
  for (std::size_t k = 0; k < sweeps.size(); ++k) {
    const auto& e = sweeps[k];
    if (e.file.empty()) continue;
    feed_until(e.stamp + kLatency);
    PointCloud cloud = io::read_cloud(run / e.file);
    cloud.stamp = e.stamp;
    replay.add_sweep(std::move(cloud));
    if (progress && (k % 10 == 0 || k + 1 == sweeps.size()))
      progress(static_cast<double>(k + 1) / static_cast<double>(sweeps.size()), "replay " + run.filename().string());
  }
  feed_until(std::numeric_limits<double>::infinity());
}

}  // namespace wiln::closed_loop

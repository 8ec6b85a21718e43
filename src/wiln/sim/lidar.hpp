#pragma once
// A spinning Robosense RS-32 (§4.1): 32 lasers at fixed elevations, 10 Hz, 0.2° azimuth steps, 200 m.
// Each column of 32 rays is fired at its own time within the sweep from the sensor pose at that time (the
// vehicle keeps moving during the 0.1 s sweep, so a raw sweep is skewed and deskewing matters). Points are
// in the sensor frame at their firing time, as a real driver outputs them, with descriptors
// time (s since cloud.stamp = sweep start), ring (0 = lowest beam) and intensity (0–255).
#include <cstdint>
#include <functional>
#include <vector>

#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/sim/rng.hpp"
#include "wiln/sim/sim_config.hpp"
#include "wiln/sim/weather.hpp"

namespace wiln::sim {

class Scene;
class Movers;

class Lidar {
 public:
  // `body_box` (base frame: min x, min y, min z, max x, max y, max z) occludes rays when self_mask is on.
  Lidar(const LidarConfig& config, std::uint64_t seed, const Eigen::Matrix<double, 6, 1>& body_box);

  int beams() const { return static_cast<int>(elev_.size()); }
  int columns() const { return columns_; }
  double period() const { return 1.0 / config_.rate_hz; }
  const Isometry3& extrinsic() const { return T_base_lidar_; }  // base_link → lidar
  const std::vector<double>& elevations() const { return elev_; }  // radians, sorted ascending (= ring order)

  // One full sweep starting at t0. base_pose(t) = world ← base_link at time t. `movers` (people, cars) are
  // cast at each column's firing time, so they move within the sweep as they do in a real one.
  PointCloud sweep(const Scene& scene, double t0, const std::function<Isometry3(double)>& base_pose,
                   const Precipitation* weather = nullptr, const Movers* movers = nullptr);

  struct Stats {
    std::int64_t rays = 0, returns = 0, precipitation = 0, self_masked = 0;
  };
  const Stats& stats() const { return stats_; }

 private:
  LidarConfig config_;
  Rng rng_;
  Isometry3 T_base_lidar_;
  std::vector<double> elev_;
  int columns_;
  std::vector<float> cos_az_, sin_az_, cos_el_, sin_el_;
  std::vector<std::uint8_t> masked_;  // [column * beams + beam]: ray blocked by the vehicle body
  Stats stats_;
};

}  // namespace wiln::sim

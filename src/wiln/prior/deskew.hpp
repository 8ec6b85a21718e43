#pragma once
// Scan deskewing (report §3.1, after Bosse & Zlot 2009): a spinning lidar takes each point at its own time,
// so a sweep taken while moving is distorted. Every point is moved into the lidar frame at one reference
// time of the sweep using the high-rate prior: p_ref = T_world_lidar(t_ref)⁻¹ · T_world_lidar(t_i) · p_i,
// with T_world_lidar(t) = T_world_robot(t) · T_robot_lidar.
//
// Speed: instead of one SE(3) interpolation per point, the relative transform is evaluated exactly on a
// grid of `grid_step` over the sweep and linearly interpolated between grid nodes (12 multiply-adds a point).
// The chord error of that linear blend is ≤ r·(ω·h)²/8: 1.3e-7 m at r = 100 m, ω = 1 rad/s, h = 0.1 ms.
#include <functional>
#include <span>
#include <string>

#include <memory>

#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/prior/point_times.hpp"
#include "wiln/prior/trajectory_buffer.hpp"
#include "wiln/prior/warnings.hpp"

namespace wiln::prior {

enum class DeskewReference { Start, End, Stamp };  // first point's time, last point's time, cloud.stamp
const char* to_string(DeskewReference r);
DeskewReference deskew_reference_from_string(const std::string& s);

struct DeskewOptions {
  bool enabled = true;
  DeskewReference reference = DeskewReference::Start;
  PointTimeOptions times;
  double grid_step = 1e-4;  // s
};

struct DeskewReport {
  bool deskewed = false;     // false: no per-point time (or disabled), cloud unchanged
  double reference_time = 0; // absolute s; the cloud's new stamp
  TimeUnit unit = TimeUnit::Seconds;
  std::string field;
  double sweep = 0;          // s, last − first point time
  double max_shift = 0;      // m, largest displacement applied to a point
};

// Moves every point i, taken at absolute time stamp + offsets[i], into one reference frame:
// `motion(t)` = T_ref_t, the transform from the sensor frame at t to the sensor frame at t_ref. Direction
// descriptors rotate with their point. Returns the largest point displacement.
double deskew_points(PointCloud& cloud, std::span<const double> offsets, double stamp,
                     const std::function<Isometry3(double)>& motion, double grid_step = 1e-4);

class Deskewer {
 public:
  explicit Deskewer(DeskewOptions options = {}, const Isometry3& robot_to_lidar = Isometry3::Identity(),
                    Warnings* warnings = nullptr);

  // Deskews `cloud` (lidar frame) with the robot trajectory; sets cloud.stamp to the reference time and, for
  // descriptor::kTime, shifts the offsets so that they stay relative to the stamp. A cloud without per-point
  // time passes through unchanged (one warning for the Deskewer's lifetime). Throws wiln::Error when the
  // trajectory does not cover the sweep (see TrajectoryBuffer::at) or the time field is unusable.
  DeskewReport apply(PointCloud& cloud, const TrajectoryBuffer& trajectory);

  const DeskewOptions& options() const { return opt_; }

 private:
  DeskewOptions opt_;
  Isometry3 T_robot_lidar_;
  // Owned when none was given; on the heap so that a copied or moved object still points at live warnings.
  std::shared_ptr<Warnings> own_warnings_;
  Warnings* warnings_;
};

}  // namespace wiln::prior

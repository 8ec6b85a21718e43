#include "wiln/prior/deskew.hpp"

#include <memory>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "wiln/core/error.hpp"

namespace wiln::prior {

const char* to_string(DeskewReference r) {
  switch (r) {
    case DeskewReference::Start: return "start";
    case DeskewReference::End: return "end";
    case DeskewReference::Stamp: return "stamp";
  }
  return "?";
}

DeskewReference deskew_reference_from_string(const std::string& s) {
  if (s == "start") return DeskewReference::Start;
  if (s == "end") return DeskewReference::End;
  if (s == "stamp") return DeskewReference::Stamp;
  throw Error("unknown deskew reference '" + s + "' (start, end, stamp)");
}

double deskew_points(PointCloud& cloud, std::span<const double> offsets, double stamp,
                     const std::function<Isometry3(double)>& motion, double grid_step) {
  const Eigen::Index n = cloud.size();
  if (static_cast<Eigen::Index>(offsets.size()) != n)
    throw Error("deskew: " + std::to_string(offsets.size()) + " point times for " + std::to_string(n) + " points");
  if (n == 0) return 0;
  if (!(grid_step > 0)) throw Error("deskew: grid_step must be positive");
  const auto [lo_it, hi_it] = std::minmax_element(offsets.begin(), offsets.end());
  const double t0 = stamp + *lo_it, t1 = stamp + *hi_it;

  // Uniform grid from t0 to t1 (both ends exact) with a step ≤ grid_step; the transform is evaluated
  // exactly at each node. A sweep of zero span still gets two (identical) nodes.
  const std::size_t intervals = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil((t1 - t0) / grid_step - 1e-9)));
  const double h = (t1 - t0) / static_cast<double>(intervals);
  std::vector<Eigen::Matrix<double, 3, 4>> grid(intervals + 1);
  for (std::size_t k = 0; k <= intervals; ++k) {
    const double t = k == intervals ? t1 : t0 + static_cast<double>(k) * h;
    grid[k] = motion(t).matrix().topRows<3>();
  }
  std::vector<Descriptor*> dirs;
  for (const auto& d : cloud.descriptors())
    if (d.is_direction && d.dim() == 3) dirs.push_back(cloud.find(d.name));

  auto& P = cloud.points();
  double max_shift2 = 0;
  const double inv_h = h > 0 ? 1.0 / h : 0.0;
  const double last = static_cast<double>(intervals - 1);
  // Spinning lidars stamp a whole column (all beams) with one time: the blended transform is kept while
  // consecutive points share their time.
  Eigen::Matrix<double, 3, 4> M = grid[0];
  double m_time = std::numeric_limits<double>::quiet_NaN();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double off = offsets[static_cast<std::size_t>(i)];
    if (off != m_time) {
      const double u = std::clamp((stamp + off - t0) * inv_h, 0.0, last + 1.0);
      const double k = std::min(std::floor(u), last);
      const double f = u - k;
      const auto& A = grid[static_cast<std::size_t>(k)];
      const auto& B = grid[static_cast<std::size_t>(k) + 1];
      M = A + f * (B - A);
      m_time = off;
    }
    const Eigen::Vector3d p = P.col(i).cast<double>();
    const Eigen::Vector3d q = M.leftCols<3>() * p + M.col(3);
    max_shift2 = std::max(max_shift2, (q - p).squaredNorm());
    P.col(i) = q.cast<float>();
    for (Descriptor* d : dirs) {
      const Eigen::Vector3d r = M.leftCols<3>() * d->data.col(i).cast<double>();
      d->data.col(i) = r.cast<float>();
    }
  }
  return std::sqrt(max_shift2);
}

Deskewer::Deskewer(DeskewOptions options, const Isometry3& robot_to_lidar, Warnings* warnings)
    : opt_(std::move(options)), T_robot_lidar_(robot_to_lidar), own_warnings_(warnings ? nullptr : std::make_shared<Warnings>()),
      warnings_(warnings ? warnings : own_warnings_.get()) {}

DeskewReport Deskewer::apply(PointCloud& cloud, const TrajectoryBuffer& trajectory) {
  DeskewReport rep;
  rep.reference_time = cloud.stamp;
  if (!opt_.enabled) return rep;
  std::optional<PointTimes> times = detect_point_times(cloud, opt_.times);
  if (!times) {
    std::string names;
    for (const auto& f : opt_.times.fields) names += (names.empty() ? "" : ", ") + f;
    warnings_->warn("deskew_no_time", "scan has no per-point time field (looked for: " + names +
                                          "): passed through without deskewing");
    return rep;
  }
  rep.unit = times->unit;
  rep.field = times->field;
  rep.sweep = times->max - times->min;
  switch (opt_.reference) {
    case DeskewReference::Start: rep.reference_time = cloud.stamp + times->min; break;
    case DeskewReference::End: rep.reference_time = cloud.stamp + times->max; break;
    case DeskewReference::Stamp: rep.reference_time = cloud.stamp; break;
  }
  const Isometry3 T_ref_world = (trajectory.at(rep.reference_time) * T_robot_lidar_).inverse();
  const auto motion = [&](double t) -> Isometry3 { return T_ref_world * trajectory.at(t) * T_robot_lidar_; };
  rep.max_shift = deskew_points(cloud, times->offsets, cloud.stamp, motion, opt_.grid_step);
  if (times->field == descriptor::kTime && times->unit == TimeUnit::Seconds)
    cloud.descriptor(descriptor::kTime).array() -= static_cast<float>(rep.reference_time - cloud.stamp);
  cloud.stamp = rep.reference_time;
  rep.deskewed = true;
  return rep;
}

}  // namespace wiln::prior

#pragma once
// Surface normals (report §3.3, post filter 1; ALGORITHMS.md §2): for each point, the n_n nearest points
// (itself included), their covariance about their mean, and the eigenvector of the smallest eigenvalue.
// The sign is oriented toward the sensor that saw the point. Neighbourhoods that do not define a plane
// (fewer than 3 points, collinear or coincident points) are flagged degenerate: their normal is set to the
// unit vector toward the sensor and descriptor normal_valid = 0; no NaN is ever written.
#include <Eigen/Core>
#include <optional>

#include "wiln/core/point_cloud.hpp"
#include "wiln/registration/kdtree.hpp"

namespace wiln::registration {

struct SurfaceNormalOptions {
  int knn = 15;  // n_n, Table 1 "surface normal points filter"
  // A neighbourhood is degenerate when its middle eigenvalue is below this fraction of the largest (a line
  // or a point, not a surface).
  double min_planarity_ratio = 1e-4;
};

// Adds descriptors "normals" (3, direction) and "normal_valid" (1) to `cloud`, using `tree` built over
// cloud.points(). Orientation: toward the per-point descriptor "observation_direction" when present, else
// toward `sensor_origin` (in the cloud's frame). Returns how many neighbourhoods were degenerate.
Eigen::Index compute_surface_normals(PointCloud& cloud, const KdTree& tree, const SurfaceNormalOptions& options,
                                     const Eigen::Vector3f& sensor_origin = Eigen::Vector3f::Zero());

// Normal of the points in `neighbourhood` (3×k); returns nullopt when degenerate.
std::optional<Eigen::Vector3f> plane_normal(const Eigen::Matrix3Xf& neighbourhood, double min_planarity_ratio);

}  // namespace wiln::registration

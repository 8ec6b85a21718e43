#pragma once
// The reference point cloud Q (the map), prepared once and reused for any number of readings: its mean is
// subtracted before building the kd-tree (numerical conditioning, as libpointmatcher does), and surface
// normals are computed (or taken from the cloud when it already has them).
#include <memory>

#include "wiln/core/point_cloud.hpp"
#include "wiln/registration/kdtree.hpp"
#include "wiln/registration/surface_normals.hpp"

namespace wiln::registration {

struct ReferenceOptions {
  SurfaceNormalOptions normals;
  bool use_existing_normals = true;  // keep the cloud's "normals" descriptor when it has one
  Eigen::Vector3f sensor_origin = Eigen::Vector3f::Zero();  // orientation target, reference frame
};

class Reference {
 public:
  // Throws wiln::Error for an empty cloud or non-finite points. The cloud is taken by value and centered in
  // place: pass it with std::move to avoid copying a million-point map (a copy of 1.5 M points with normals
  // and view directions is ≈ 40 MB, ≈ 15 ms).
  Reference(PointCloud cloud, const ReferenceOptions& options, bool need_normals = true);
  // The kd-tree refers to this object's points: not copyable, not movable (hold it by pointer).
  Reference(const Reference&) = delete;
  Reference& operator=(const Reference&) = delete;

  const PointCloud& cloud() const { return cloud_; }  // points centered: add mean() for the frame
  const Eigen::Vector3d& mean() const { return mean_; }
  const Eigen::Matrix3Xf& centered_points() const { return cloud_.points(); }
  const KdTree& tree() const { return *tree_; }
  bool has_normals() const { return cloud_.has(descriptor::kNormals); }
  Eigen::Index degenerate_normals() const { return degenerate_; }
  double preparation_ms() const { return prep_ms_; }
  Eigen::Index size() const { return cloud_.size(); }

 private:
  PointCloud cloud_;
  Eigen::Vector3d mean_ = Eigen::Vector3d::Zero();
  std::unique_ptr<KdTree> tree_;
  Eigen::Index degenerate_ = 0;
  double prep_ms_ = 0;
};

}  // namespace wiln::registration

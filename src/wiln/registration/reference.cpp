#include "wiln/registration/reference.hpp"

#include <chrono>

#include "wiln/core/error.hpp"

namespace wiln::registration {

Reference::Reference(PointCloud cloud, const ReferenceOptions& options, bool need_normals) : cloud_(std::move(cloud)) {
  const auto t0 = std::chrono::steady_clock::now();
  if (cloud_.empty()) throw Error("reference point cloud is empty");
  Eigen::Matrix3Xf& P = cloud_.points();
  // One pass: finiteness and the mean (double: 10⁶ float coordinates hundreds of metres from the origin).
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  bool finite = true;
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    const Eigen::Vector3f p = P.col(i);
    finite &= p.allFinite();
    sum += p.cast<double>();
  }
  if (!finite) throw Error("reference point cloud holds non-finite points");
  mean_ = sum / static_cast<double>(P.cols());

  P.colwise() -= mean_.cast<float>();
  tree_ = std::make_unique<KdTree>(P);

  const bool have = cloud_.has(descriptor::kNormals) && cloud_.descriptor(descriptor::kNormals).rows() == 3;
  if (need_normals && !(have && options.use_existing_normals)) {
    const Eigen::Vector3f origin = options.sensor_origin - mean_.cast<float>();
    degenerate_ = compute_surface_normals(cloud_, *tree_, options.normals, origin);
  } else if (have) {
    // Normals given with the cloud: sanitize them (unit length; zero or non-finite → degenerate). A given
    // normal_valid = 0 (a neighbourhood flagged degenerate by whoever computed the normals) stays degenerate.
    const bool had_valid = cloud_.has(descriptor::kNormalValid) && cloud_.descriptor(descriptor::kNormalValid).rows() == 1;
    if (!had_valid) cloud_.add_descriptor(descriptor::kNormalValid, 1, 1.0f);  // before taking references
    if (auto* d = cloud_.find(descriptor::kNormals)) d->is_direction = true;
    Eigen::MatrixXf& N = cloud_.descriptor(descriptor::kNormals);
    Eigen::MatrixXf& valid = cloud_.descriptor(descriptor::kNormalValid);
    for (Eigen::Index i = 0; i < N.cols(); ++i) {
      const float len = N.col(i).norm();
      if (!(len > 1e-6f) || !N.col(i).allFinite() || !(valid(0, i) > 0)) {
        N.col(i) = Eigen::Vector3f::UnitZ();
        valid(0, i) = 0.0f;
        ++degenerate_;
      } else {
        N.col(i) /= len;
        valid(0, i) = 1.0f;
      }
    }
  }
  prep_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace wiln::registration

#include "wiln/registration/surface_normals.hpp"

#include <Eigen/Eigenvalues>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <atomic>
#include <vector>

namespace wiln::registration {

namespace {
// Normal from a covariance accumulated in double (points are metres from the map mean: float sums of
// squares would lose the small eigenvalue).
std::optional<Eigen::Vector3f> normal_from(const Eigen::Matrix3d& second_moment, const Eigen::Vector3d& sum, int n,
                                           double min_ratio) {
  if (n < 3) return std::nullopt;
  const Eigen::Vector3d mean = sum / n;
  const Eigen::Matrix3d cov = second_moment / n - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  if (!(ev(2) > 0) || !(ev(1) > min_ratio * ev(2)) || !es.eigenvectors().allFinite()) return std::nullopt;
  Eigen::Vector3d nrm = es.eigenvectors().col(0);
  const double len = nrm.norm();
  if (!(len > 0.5)) return std::nullopt;
  return (nrm / len).cast<float>();
}
}  // namespace

std::optional<Eigen::Vector3f> plane_normal(const Eigen::Matrix3Xf& nb, double min_planarity_ratio) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (Eigen::Index j = 0; j < nb.cols(); ++j) {
    const Eigen::Vector3d p = nb.col(j).cast<double>();
    s += p;
    m += p * p.transpose();
  }
  return normal_from(m, s, static_cast<int>(nb.cols()), min_planarity_ratio);
}

Eigen::Index compute_surface_normals(PointCloud& cloud, const KdTree& tree, const SurfaceNormalOptions& options,
                                     const Eigen::Vector3f& sensor_origin) {
  const Eigen::Index n = cloud.size();
  // Add both descriptors before taking references: adding one may move the other.
  cloud.add_descriptor(descriptor::kNormals, 3, 0.0f, true);
  cloud.add_descriptor(descriptor::kNormalValid, 1, 0.0f);
  Eigen::MatrixXf& normals = cloud.descriptor(descriptor::kNormals);
  Eigen::MatrixXf& valid = cloud.descriptor(descriptor::kNormalValid);
  const Eigen::MatrixXf* obs = cloud.has(descriptor::kObservationDirection)
                                   ? &cloud.descriptor(descriptor::kObservationDirection)
                                   : nullptr;
  const auto& P = cloud.points();
  const int k = std::max(1, options.knn);
  std::atomic<Eigen::Index> degenerate_total{0};

  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, n, 512), [&](const tbb::blocked_range<Eigen::Index>& r) {
    std::vector<std::uint32_t> idx(static_cast<size_t>(k));
    std::vector<float> d2(static_cast<size_t>(k));
    Eigen::Index degenerate = 0;
    for (Eigen::Index i = r.begin(); i != r.end(); ++i) {
      const Eigen::Vector3f p = P.col(i);
      const int found = tree.knn(p.data(), k, std::numeric_limits<float>::infinity(), 0.0f, idx.data(), d2.data());
      Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      for (int j = 0; j < found; ++j) {
        // Relative to the query point: keeps the covariance well conditioned far from the origin.
        const Eigen::Vector3d q = (P.col(idx[static_cast<size_t>(j)]) - p).cast<double>();
        s += q;
        m += q * q.transpose();
      }
      Eigen::Vector3f toward = obs ? Eigen::Vector3f(obs->col(i)) : Eigen::Vector3f(sensor_origin - p);
      if (!(toward.squaredNorm() > 0) || !toward.allFinite()) toward = Eigen::Vector3f::UnitZ();
      const auto nrm = normal_from(m, s, found, options.min_planarity_ratio);
      Eigen::Vector3f out;
      if (nrm) {
        out = nrm->dot(toward) < 0 ? Eigen::Vector3f(-*nrm) : *nrm;
        valid(0, i) = 1.0f;
      } else {
        out = toward / toward.norm();
        valid(0, i) = 0.0f;
        ++degenerate;
      }
      // Element-wise: GCC 12 warns (falsely) on a vectorized 3-float store into a matrix column.
      normals(0, i) = out.x();
      normals(1, i) = out.y();
      normals(2, i) = out.z();
    }
    degenerate_total += degenerate;
  });

  return degenerate_total.load();
}

}  // namespace wiln::registration

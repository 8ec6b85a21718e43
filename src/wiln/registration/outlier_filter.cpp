#include "wiln/registration/outlier_filter.hpp"

#include <algorithm>
#include <cmath>

#include "wiln/core/error.hpp"

namespace wiln::registration {

TrimmedDistanceOutlierFilter::TrimmedDistanceOutlierFilter(double ratio) : ratio_(ratio) {
  if (!(ratio > 0.0 && ratio <= 1.0)) throw ConfigError("trimmed distance outlier filter: ratio must be in (0, 1]");
}

std::size_t TrimmedDistanceOutlierFilter::compute(const Matches& matches, std::vector<float>& weights) const {
  const std::size_t slots = matches.sq_distance.size();
  weights.assign(slots, 0.0f);
  scratch_.clear();
  const int k = matches.knn;
  for (Eigen::Index i = 0; i < matches.reading_size(); ++i)
    for (int j = 0; j < matches.count[static_cast<size_t>(i)]; ++j)
      scratch_.push_back(matches.sq_distance[static_cast<size_t>(i) * k + j]);
  if (scratch_.empty()) return 0;
  float limit;
  if (ratio_ >= 1.0) {
    limit = *std::max_element(scratch_.begin(), scratch_.end());
  } else {
    const auto nth = scratch_.begin() + static_cast<std::ptrdiff_t>(static_cast<double>(scratch_.size()) * ratio_);
    std::nth_element(scratch_.begin(), nth, scratch_.end());
    limit = *nth;
  }
  std::size_t kept = 0;
  for (Eigen::Index i = 0; i < matches.reading_size(); ++i)
    for (int j = 0; j < matches.count[static_cast<size_t>(i)]; ++j) {
      const size_t s = static_cast<size_t>(i) * k + j;
      if (matches.sq_distance[s] <= limit) {
        weights[s] = 1.0f;
        ++kept;
      }
    }
  return kept;
}

SurfaceNormalOutlierFilter::SurfaceNormalOutlierFilter(double max_angle, int knn)
    : max_angle_(max_angle), min_cos_(static_cast<float>(std::cos(max_angle))), knn_(knn) {
  if (!(max_angle > 0 && max_angle <= M_PI / 2)) throw ConfigError("surface normal outlier filter: max_angle must be in (0, π/2]");
  if (knn < 3) throw ConfigError("surface normal outlier filter: knn must be ≥ 3");
}

void SurfaceNormalOutlierFilter::apply(const Matches& m, const Eigen::Matrix3Xf& rn, const Eigen::MatrixXf& qn,
                                       std::vector<float>& weights) const {
  for (Eigen::Index i = 0; i < m.reading_size(); ++i)
    for (int j = 0; j < m.count[static_cast<size_t>(i)]; ++j) {
      const size_t s = static_cast<size_t>(i) * m.knn + j;
      if (weights[s] <= 0) continue;
      const float c = std::abs(rn.col(i).dot(qn.col(m.reference[s])));
      if (!(c >= min_cos_)) weights[s] = 0.0f;
    }
}

}  // namespace wiln::registration

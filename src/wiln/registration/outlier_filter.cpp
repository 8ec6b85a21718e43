#include "wiln/registration/outlier_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "wiln/core/error.hpp"

namespace wiln::registration {

TrimmedDistanceOutlierFilter::TrimmedDistanceOutlierFilter(double ratio) : ratio_(ratio) {
  if (!(ratio > 0.0 && ratio <= 1.0)) throw ConfigError("trimmed distance outlier filter: ratio must be in (0, 1]");
}

namespace {
// Bits of a non-negative float, ordered as the floats are (IEEE 754: for x, y ≥ 0, x < y ⇔ bits(x) < bits(y)).
std::uint32_t bits(float x) {
  std::uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}
}  // namespace

std::size_t TrimmedDistanceOutlierFilter::compute(const Matches& matches, std::vector<float>& weights) const {
  const std::size_t slots = matches.sq_distance.size();
  weights.assign(slots, 0.0f);
  const int k = matches.knn;
  const Eigen::Index n = matches.reading_size();
  std::size_t total = 0;
  for (Eigen::Index i = 0; i < n; ++i) total += matches.count[static_cast<size_t>(i)];
  if (total == 0) return 0;
  // The quantile: the element at rank ⌊total·η_d⌋ of the sorted pair distances (what nth_element over all
  // of them returns), found as a radix select: a histogram of the top 16 bits of the (non-negative) float
  // distances gives the bucket holding that rank, then nth_element runs on that bucket only.
  float limit;
  if (ratio_ >= 1.0) {
    limit = 0.0f;
    for (Eigen::Index i = 0; i < n; ++i)
      for (int j = 0; j < matches.count[static_cast<size_t>(i)]; ++j)
        limit = std::max(limit, matches.sq_distance[static_cast<size_t>(i) * k + j]);
  } else {
    const auto rank = static_cast<std::size_t>(static_cast<double>(total) * ratio_);
    histogram_.assign(1 << 16, 0);
    for (Eigen::Index i = 0; i < n; ++i)
      for (int j = 0; j < matches.count[static_cast<size_t>(i)]; ++j)
        ++histogram_[bits(matches.sq_distance[static_cast<size_t>(i) * k + j]) >> 16];
    std::size_t below = 0, bucket = 0;
    while (below + histogram_[bucket] <= rank) below += histogram_[bucket++];
    scratch_.clear();
    for (Eigen::Index i = 0; i < n; ++i)
      for (int j = 0; j < matches.count[static_cast<size_t>(i)]; ++j) {
        const float d = matches.sq_distance[static_cast<size_t>(i) * k + j];
        if ((bits(d) >> 16) == bucket) scratch_.push_back(d);
      }
    const auto nth = scratch_.begin() + static_cast<std::ptrdiff_t>(rank - below);
    std::nth_element(scratch_.begin(), nth, scratch_.end());
    limit = *nth;
  }
  std::size_t kept = 0;
  for (Eigen::Index i = 0; i < n; ++i)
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

void SurfaceNormalOutlierFilter::apply(const Matches& m, const Eigen::Matrix3Xf& rn, const Eigen::MatrixXf* rvalid,
                                       const Eigen::MatrixXf& qn, const Eigen::MatrixXf* qvalid,
                                       std::vector<float>& weights) const {
  for (Eigen::Index i = 0; i < m.reading_size(); ++i) {
    if (rvalid && !((*rvalid)(0, i) > 0)) continue;  // no reading normal to compare
    for (int j = 0; j < m.count[static_cast<size_t>(i)]; ++j) {
      const size_t s = static_cast<size_t>(i) * m.knn + j;
      if (weights[s] <= 0) continue;
      const auto q = m.reference[s];
      if (qvalid && !((*qvalid)(0, q) > 0)) continue;
      const float c = std::abs(rn.col(i).dot(qn.col(q)));
      if (!(c >= min_cos_)) weights[s] = 0.0f;
    }
  }
}

}  // namespace wiln::registration

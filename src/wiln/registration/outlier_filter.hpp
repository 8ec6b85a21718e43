#pragma once
// Trimmed distance outlier filter (report §3.2, Table 1: η_d = 0.7): binary weights, 1 for the η_d share of
// pairs with the smallest distance, 0 for the rest (libpointmatcher's TrimmedDistOutlierFilter: the
// quantile is the element nth_element puts at rank ⌊η_d·pairs⌋ over all pair distances; wiln finds the same
// element by a radix select, ≈ 5× faster on 266 k pairs).
#include <cstdint>
#include <vector>

#include "wiln/registration/matcher.hpp"

namespace wiln::registration {

class TrimmedDistanceOutlierFilter {
 public:
  explicit TrimmedDistanceOutlierFilter(double ratio);
  double ratio() const { return ratio_; }
  // Writes one weight per pair slot of `matches` (0 for empty slots). Returns the number of pairs kept.
  std::size_t compute(const Matches& matches, std::vector<float>& weights) const;

 private:
  double ratio_;
  mutable std::vector<float> scratch_;
  mutable std::vector<std::uint32_t> histogram_;
};

// Surface-normal outlier filter (libpointmatcher's SurfaceNormalOutlierFilter; not in Table 1): a pair is
// rejected when the reading point's normal and the reference normal differ by more than max_angle (normals
// are sign-ambiguous: |cos| is compared). Needs reading normals, computed once per reading. A pair where either
// normal is degenerate (descriptor normal_valid = 0: a line, a lone point; its "normal" is only the direction to
// the sensor) is not judged: kept, as libpointmatcher keeps pairs it has no normal information for.
class SurfaceNormalOutlierFilter {
 public:
  SurfaceNormalOutlierFilter(double max_angle, int knn);
  double max_angle() const { return max_angle_; }
  int knn() const { return knn_; }
  // Multiplies `weights` by 0 where the normals disagree. reading_normals: 3×N in the reference frame. The
  // validity rows (normal_valid, 1×N) may be null: every normal is then taken as valid.
  void apply(const Matches& matches, const Eigen::Matrix3Xf& reading_normals, const Eigen::MatrixXf* reading_valid,
             const Eigen::MatrixXf& reference_normals, const Eigen::MatrixXf* reference_valid,
             std::vector<float>& weights) const;

 private:
  double max_angle_;
  float min_cos_;
  int knn_;
};

}  // namespace wiln::registration

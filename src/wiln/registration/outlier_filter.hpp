#pragma once
// Trimmed distance outlier filter (report §3.2, Table 1: η_d = 0.7): binary weights, 1 for the η_d share of
// pairs with the smallest distance, 0 for the rest (libpointmatcher's TrimmedDistOutlierFilter: the
// quantile is taken with nth_element over all pair distances).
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
};

}  // namespace wiln::registration

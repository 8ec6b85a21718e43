#include "wiln/registration/transformation_checkers.hpp"

#include "wiln/core/error.hpp"

namespace wiln::registration {

TransformationCheckers::TransformationCheckers(const TransformationCheckerOptions& o) : options_(o) {
  if (o.smooth_length < 1) throw ConfigError("differential checker: smooth_length must be ≥ 1");
  if (o.max_iterations < 1) throw ConfigError("counter checker: max_iterations must be ≥ 1");
  if (!(o.min_diff_rotation > 0) || !(o.min_diff_translation > 0))
    throw ConfigError("differential checker: thresholds must be positive");
}

void TransformationCheckers::init(const Isometry3& prior) {
  prior_ = prior;
  history_.clear();
  history_.push_back(prior);
  last_rot_ = last_trans_ = 0;
}

CheckStatus TransformationCheckers::check(const Isometry3& estimate, int iteration) {
  if (!estimate.matrix().allFinite()) return CheckStatus::NotFinite;
  history_.push_back(estimate);
  const auto L = static_cast<size_t>(options_.smooth_length);
  while (history_.size() > L + 1) history_.pop_front();

  last_rot_ = rotation_angle(estimate.linear() * prior_.linear().transpose());
  last_trans_ = (estimate.translation() - prior_.translation()).norm();
  if (options_.bound_enabled && (last_rot_ > options_.max_rotation || last_trans_ > options_.max_translation))
    return CheckStatus::BoundExceeded;

  if (history_.size() > L) {
    double rot = 0, trans = 0;
    for (size_t k = history_.size() - L; k < history_.size(); ++k) {
      rot += rotation_angle(history_[k].linear() * history_[k - 1].linear().transpose());
      trans += (history_[k].translation() - history_[k - 1].translation()).norm();
    }
    if (rot / static_cast<double>(L) < options_.min_diff_rotation &&
        trans / static_cast<double>(L) < options_.min_diff_translation)
      return CheckStatus::Converged;
  }
  if (iteration >= options_.max_iterations) return CheckStatus::MaxIterations;
  return CheckStatus::Continue;
}

}  // namespace wiln::registration

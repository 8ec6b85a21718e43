#pragma once
// Transformation checkers (report §3.2, Table 1; ALGORITHMS.md §1). They decide after every iteration
// whether ICP goes on, has converged, has run out of iterations, or must report an error:
//  - differential: converged when the mean rotation and translation change over the last smooth_length
//    iterations fall below ε_θ = 0.001 rad and ε_t = 0.01 m (libpointmatcher semantics);
//  - counter: stop after i_max = 40 iterations and return the last estimate (not an error);
//  - bound: error when the estimate has moved farther than a rotation / translation norm from the prior
//    (the report's "an error is raised if the prior error exceeds predefined thresholds").
#include <deque>
#include <string>

#include "wiln/core/transform.hpp"

namespace wiln::registration {

struct TransformationCheckerOptions {
  double min_diff_rotation = 0.001;   // ε_θ, rad
  double min_diff_translation = 0.01; // ε_t, m
  int smooth_length = 2;              // WILN's configs; libpointmatcher's default is 3
  int max_iterations = 40;            // i_max
  bool bound_enabled = true;
  double max_rotation = 1.0;     // rad, from the prior
  double max_translation = 5.0;  // m, from the prior
};

enum class CheckStatus { Continue, Converged, MaxIterations, BoundExceeded, NotFinite };

class TransformationCheckers {
 public:
  explicit TransformationCheckers(const TransformationCheckerOptions& options);
  const TransformationCheckerOptions& options() const { return options_; }
  void init(const Isometry3& prior);
  // `iteration` counts completed iterations (1 after the first update).
  CheckStatus check(const Isometry3& estimate, int iteration);
  // Distance of the last checked estimate from the prior, for messages.
  double last_rotation_from_prior() const { return last_rot_; }
  double last_translation_from_prior() const { return last_trans_; }

 private:
  TransformationCheckerOptions options_;
  Isometry3 prior_ = Isometry3::Identity();
  std::deque<Isometry3> history_;
  double last_rot_ = 0, last_trans_ = 0;
};

}  // namespace wiln::registration

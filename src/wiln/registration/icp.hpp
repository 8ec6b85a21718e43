#pragma once
// The ICP chain of report §3.2 (Fig. 3): reading filters → prior → loop { kd-tree matcher → trimmed
// outlier filter → error minimizer → compose → transformation checkers }. The reference is prepared once
// (Reference) and reused for every reading.
//
// Failures (no matches, a bound violation, a non-finite estimate, too few pairs) are reported in the
// result, never thrown and never returned as if they were a transform to use: check IcpResult::usable().
#include <memory>
#include <optional>
#include <string>

#include "wiln/core/config.hpp"
#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/registration/error_minimizer.hpp"
#include "wiln/registration/matcher.hpp"
#include "wiln/registration/outlier_filter.hpp"
#include "wiln/registration/reading_filters.hpp"
#include "wiln/registration/reference.hpp"
#include "wiln/registration/transformation_checkers.hpp"

namespace wiln::registration {

struct IcpConfig {
  ReadingFilterChain reading_filters = table1_reading_filters();
  ReferenceOptions reference;
  MatcherOptions matcher;
  double trimmed_ratio = 0.7;  // η_d
  // Optional surface-normal outlier filter (max_angle rad, reading-normal knn); off when max_angle == 0.
  double normal_max_angle = 0.0;
  int reading_normal_knn = 12;
  ErrorMinimizerOptions error_minimizer;
  TransformationCheckerOptions transformation_checkers;
  // m: a reading point "overlaps" the map when a map point is this close at the solution (the report's scan
  // overlap, §5.3 and Fig. 15: 0.5 m).
  double overlap_distance = 0.5;
};

// Reads the `registration` section (see config/wiln.yaml); absent keys take Table 1's values, unknown keys
// and out-of-range values are ConfigErrors naming the key.
IcpConfig read_icp_config(config::Section registration);

enum class StopReason { Converged, MaxIterations, BoundExceeded, NoMatches, TooFewPairs, NotFinite, EmptyReading };
const char* to_string(StopReason r);

// One ICP iteration, recorded when tracing is on (libpointmatcher calls this the inspector's job).
struct IterationTrace {
  Isometry3 estimate = Isometry3::Identity();  // after the update
  double step_translation = 0, step_rotation = 0;  // size of the update, m / rad
  std::size_t pairs_kept = 0;      // pairs with weight 1 after the outlier filter
  double trim_distance = 0;        // largest kept pair distance, m
  double kept_median_range = 0;    // median sensor range of the reading points with a kept pair, m
  double mean_error = 0;           // mean |error| of kept pairs before the update, m
  Eigen::VectorXd eigenvalues;     // of A at this iteration, about the sensor (as IcpResult::eigenvalues)
};

// Wall-clock time per stage of one registration, ms (the stages of report Fig. 3). Measured with
// steady_clock around each stage (≈ 20 ns per reading): cheap enough to be always on.
struct IcpTimings {
  double filters = 0;      // reading filters and NaN removal (register_reading only)
  double first_match = 0;  // the first matcher pass (from the prior)
  double match = 0;        // every later matcher pass, the diagnostic pass at the solution included
  double outlier = 0;      // outlier filters, all passes
  double minimizer = 0;    // error minimizer (normal equations and solve), all passes
  double total = 0;        // = IcpResult::time_ms plus filters
};

struct IcpResult {
  Isometry3 transform = Isometry3::Identity();  // maps reading points into the reference frame
  bool converged = false;
  StopReason stop_reason = StopReason::EmptyReading;
  std::string message;  // human-readable detail of the stop
  int iterations = 0;
  // Diagnostics at the returned transform (one matching pass after the last update):
  double residual = 0;  // mean |error| of accepted pairs (point-to-plane distance, or point distance), m
  // The report's scan overlap (§5.3): share of the filtered reading points with a map point within
  // IcpConfig::overlap_distance at the solution (by the matcher's nearest neighbour, exact when ε = 0, else within
  // (1 + ε) of it: a point then counts only when its found neighbour is close enough). A registration stuck off the
  // map, or a map changed under snow, lowers it; a good match in a dense map is near 1.
  double overlap = 0;
  // Share of filtered reading points with at least one pair kept by the outlier filters (always ≥ 1 − (1 − η_d)·…
  // whatever the pose when points have n_m neighbours within d_max: not a measure of alignment).
  double paired_share = 0;
  std::size_t pairs = 0;
  Eigen::VectorXd eigenvalues;   // of the normal matrix A about the sensor, ascending; 6 (rx ry rz tx ty tz) or 4 (yaw tx ty tz)
  Eigen::MatrixXd eigenvectors;  // columns, same order
  Eigen::Index reading_points = 0;  // after the reading filters
  double time_ms = 0;  // registration only (reference preparation is Reference::preparation_ms)
  std::int64_t kd_searches = 0, kd_reused = 0;  // matcher work, summed over iterations
  IcpTimings timing;
  std::vector<IterationTrace> trace;  // filled when Icp::set_tracing(true)
  // A transform that may be used: converged, or stopped by the counter checker.
  bool usable() const { return stop_reason == StopReason::Converged || stop_reason == StopReason::MaxIterations; }
};

class Icp {
 public:
  explicit Icp(IcpConfig config);
  const IcpConfig& config() const { return config_; }
  void set_tracing(bool on) { tracing_ = on; }

  // Prepares the reference (mean, kd-tree, normals). Throws wiln::Error for an empty / non-finite cloud.
  void set_reference(PointCloud reference);
  void set_reference(std::shared_ptr<const Reference> reference);
  const Reference& reference() const;
  std::shared_ptr<const Reference> shared_reference() const { return reference_; }
  bool has_reference() const { return reference_ != nullptr; }

  // Registers `reading` (in its sensor frame; reading filters are applied here) starting from `prior`.
  IcpResult register_reading(const PointCloud& reading, const Isometry3& prior = Isometry3::Identity());
  // The same without the reading filters (the caller filtered already).
  IcpResult register_filtered(const PointCloud& filtered_reading, const Isometry3& prior = Isometry3::Identity());

 private:
  IcpConfig config_;
  std::shared_ptr<const Reference> reference_;
  KdTreeMatcher matcher_;
  TrimmedDistanceOutlierFilter outlier_filter_;
  std::optional<SurfaceNormalOutlierFilter> normal_filter_;
  ErrorMinimizer minimizer_;
  bool tracing_ = false;
};

}  // namespace wiln::registration

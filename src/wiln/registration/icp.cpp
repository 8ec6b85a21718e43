#include "wiln/registration/icp.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "wiln/core/error.hpp"

namespace wiln::registration {

namespace {
// The normal matrix A (built about the reference's centroid, where the minimizer works) about the sensor at c
// (its position in that frame): moving a twist's origin by c changes its linear part by ω × c, so
// A' = N⁻ᵀ A N⁻¹ with N⁻¹ = [[I, 0], [[c]×, I]] (6-DOF, rx ry rz tx ty tz; 4-DOF yaw tx ty tz: −ẑ × c). Without
// this the rotation eigenvalues scaled with the distance to the map's mean (tens of metres behind a teaching
// robot) and depended on how the map was cropped.
Eigen::MatrixXd about_sensor(const Eigen::MatrixXd& A, const Eigen::Vector3d& c) {
  const Eigen::Index dim = A.rows();
  Eigen::MatrixXd n_inv = Eigen::MatrixXd::Identity(dim, dim);
  if (dim == 6) {
    n_inv.block<3, 3>(3, 0) << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0;  // [c]×
  } else if (dim == 4) {
    n_inv.block<3, 1>(1, 0) = -Eigen::Vector3d::UnitZ().cross(c);
  }
  return n_inv.transpose() * A * n_inv;
}
}  // namespace

IcpConfig read_icp_config(config::Section reg) {
  IcpConfig c;
  c.reading_filters = make_reading_filters(reg, "reading_filters", table1_reading_filters());

  auto ref = reg.child("reference");
  {
    auto sn = ref.child("surface_normals");
    c.reference.normals.knn = sn.integer("knn", 15, 3, 200);
    c.reference.normals.min_planarity_ratio = sn.number("min_planarity_ratio", 1e-4, 0.0, 1.0);
    sn.finish();
    c.reference.use_existing_normals = ref.flag("use_existing_normals", true);
    const auto o = ref.numbers("sensor_origin", {0, 0, 0}, 3);
    c.reference.sensor_origin = Eigen::Vector3f(static_cast<float>(o[0]), static_cast<float>(o[1]), static_cast<float>(o[2]));
    ref.finish();
  }

  auto m = reg.child("matcher");
  c.matcher.knn = m.integer("knn", 7, 1, 64);
  c.matcher.epsilon = m.number("epsilon", 1.0, 0.0, 100.0);
  c.matcher.max_distance = m.number("max_distance", 2.0, 1e-4, 1e4);
  c.matcher.reuse_neighbours = m.flag("reuse_neighbours", true);
  c.matcher.reuse_extra = m.integer("reuse_extra", c.matcher.reuse_extra, 0, 128);
  c.matcher.reuse_margin = m.number("reuse_margin", c.matcher.reuse_margin, 0.0, 1e3);
  c.matcher.reuse_max_step = m.number("reuse_max_step", c.matcher.reuse_max_step, 0.0, 1e3);
  c.matcher.reuse_anchor_epsilon = m.number("reuse_anchor_epsilon", c.matcher.reuse_anchor_epsilon, 0.0, 100.0);
  if (c.matcher.reuse_anchor_epsilon > c.matcher.epsilon)
    throw ConfigError("config: '" + m.path() + ".reuse_anchor_epsilon' must not exceed epsilon");
  m.finish();

  auto of = reg.child("outlier_filter");
  {
    auto t = of.child("trimmed_distance");
    c.trimmed_ratio = t.number("ratio", 0.7, 1e-6, 1.0);
    t.finish();
    if (of.has("surface_normal")) {
      auto sn = of.child("surface_normal");
      c.normal_max_angle = sn.number("max_angle", 0.42, 1e-6, M_PI / 2);
      c.reading_normal_knn = sn.integer("knn", 12, 3, 200);
      sn.finish();
    } else {
      of.raw("surface_normal");
    }
    of.finish();
  }

  auto em = reg.child("error_minimizer");
  const std::string type = em.text("type", "point_to_plane", {"point_to_plane", "point_to_point"});
  c.error_minimizer.type = type == "point_to_plane" ? ErrorMinimizerType::PointToPlane : ErrorMinimizerType::PointToPoint;
  c.error_minimizer.force_4dof = em.flag("force_4dof", ErrorMinimizerOptions{}.force_4dof);
  em.finish();

  auto tc = reg.child("transformation_checkers");
  {
    auto d = tc.child("differential");
    c.transformation_checkers.min_diff_rotation = d.number("min_diff_rotation", 0.001, 1e-12, 10.0);
    c.transformation_checkers.min_diff_translation = d.number("min_diff_translation", 0.01, 1e-12, 100.0);
    c.transformation_checkers.smooth_length = d.integer("smooth_length", 2, 1, 100);
    d.finish();
    auto cn = tc.child("counter");
    c.transformation_checkers.max_iterations = cn.integer("max_iterations", 40, 1, 100000);
    cn.finish();
    auto b = tc.child("bound");
    c.transformation_checkers.bound_enabled = b.flag("enabled", true);
    c.transformation_checkers.max_rotation = b.number("max_rotation", 1.0, 0.0, 10.0);
    c.transformation_checkers.max_translation = b.number("max_translation", 5.0, 0.0, 1e6);
    b.finish();
    tc.finish();
  }
  c.overlap_distance = reg.number("overlap_distance", 0.5, 1e-3, 100.0);
  reg.finish();
  return c;
}

const char* to_string(StopReason r) {
  switch (r) {
    case StopReason::Converged: return "converged";
    case StopReason::MaxIterations: return "max_iterations";
    case StopReason::BoundExceeded: return "bound_exceeded";
    case StopReason::NoMatches: return "no_matches";
    case StopReason::TooFewPairs: return "too_few_pairs";
    case StopReason::NotFinite: return "not_finite";
    case StopReason::EmptyReading: return "empty_reading";
  }
  return "unknown";
}

Icp::Icp(IcpConfig config)
    : config_(std::move(config)),
      matcher_(config_.matcher),
      outlier_filter_(config_.trimmed_ratio),
      minimizer_(config_.error_minimizer) {
  if (config_.normal_max_angle > 0) normal_filter_.emplace(config_.normal_max_angle, config_.reading_normal_knn);
  TransformationCheckers validate(config_.transformation_checkers);
  (void)validate;
}

void Icp::set_reference(PointCloud reference) {
  const bool need_normals = config_.error_minimizer.type == ErrorMinimizerType::PointToPlane;
  reference_ = std::make_shared<const Reference>(std::move(reference), config_.reference, need_normals);
  matcher_.reset();
}

void Icp::set_reference(std::shared_ptr<const Reference> reference) {
  if (!reference) throw Error("set_reference: null reference");
  reference_ = std::move(reference);
  matcher_.reset();
}

const Reference& Icp::reference() const {
  if (!reference_) throw Error("ICP has no reference");
  return *reference_;
}

IcpResult Icp::register_reading(const PointCloud& reading, const Isometry3& prior) {
  const auto t0 = std::chrono::steady_clock::now();
  // NaN / inf can never be matched; (0,0,0) is the readers' business. Positions only: ICP needs no more.
  const PointCloud filtered = filtered_points(config_.reading_filters, reading);
  const double filters_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  IcpResult r = register_filtered(filtered, prior);
  r.timing.filters = filters_ms;
  r.timing.total += filters_ms;
  return r;
}

IcpResult Icp::register_filtered(const PointCloud& reading, const Isometry3& prior) {
  const auto t0 = std::chrono::steady_clock::now();
  IcpResult res;
  res.transform = prior;
  res.reading_points = reading.size();
  auto elapsed = [&] {
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    res.timing.total = ms;
    return ms;
  };
  using Clock = std::chrono::steady_clock;
  auto ms_between = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  bool first_pass = true;
  const Reference& ref = reference();
  if (reading.empty()) {
    res.stop_reason = StopReason::EmptyReading;
    res.message = "the reading is empty after the reading filters";
    res.time_ms = elapsed();
    return res;
  }
  if (!reading.points().allFinite()) {
    res.stop_reason = StopReason::NotFinite;
    res.message = "the reading holds non-finite points";
    res.time_ms = elapsed();
    return res;
  }
  if (!prior.matrix().allFinite()) {
    res.stop_reason = StopReason::NotFinite;
    res.message = "the prior is not finite";
    res.time_ms = elapsed();
    return res;
  }

  // Work in the reference's centered frame: Tc = Tr(−μ)·T.
  Isometry3 center = Isometry3::Identity();
  center.translation() = -ref.mean();
  Isometry3 Tc = center * prior;
  const Eigen::Matrix3Xf& P = reading.points();
  Eigen::Matrix3Xf Pc(3, P.cols());
  auto transform_reading = [&](const Isometry3& T) {
    const Eigen::Matrix3f R = T.linear().cast<float>();
    const Eigen::Vector3f t = T.translation().cast<float>();
    Pc.noalias() = R * P;
    Pc.colwise() += t;
  };

  TransformationCheckers checkers(config_.transformation_checkers);
  checkers.init(prior);
  matcher_.reset();
  Matches matches;
  std::vector<float> weights;
  const Eigen::MatrixXf* normals = ref.has_normals() ? &ref.cloud().descriptor(descriptor::kNormals) : nullptr;
  const Eigen::MatrixXf* valid = ref.cloud().has(descriptor::kNormalValid) ? &ref.cloud().descriptor(descriptor::kNormalValid) : nullptr;
  MinimizerInput in{&Pc, &ref.centered_points(), normals, valid, &matches, &weights};

  // Reading normals (sensor frame) for the surface-normal outlier filter, computed once per reading.
  Eigen::Matrix3Xf reading_normals, reading_normals_c;
  Eigen::MatrixXf reading_valid;
  if (normal_filter_) {
    if (!normals) throw Error("the surface normal outlier filter needs reference normals (point_to_plane)");
    PointCloud tmp(P);
    KdTree rtree(tmp.points());
    SurfaceNormalOptions so;
    so.knn = normal_filter_->knn();
    compute_surface_normals(tmp, rtree, so);
    reading_normals = tmp.descriptor(descriptor::kNormals);
    reading_valid = tmp.descriptor(descriptor::kNormalValid);
  }

  auto match_and_weigh = [&]() -> std::size_t {
    const auto m0 = Clock::now();
    matcher_.match(ref.tree(), Pc, matches);
    const auto m1 = Clock::now();
    (first_pass ? res.timing.first_match : res.timing.match) += ms_between(m0, m1);
    first_pass = false;
    res.kd_searches += matcher_.stats().searches;
    res.kd_reused += matcher_.stats().reused;
    std::size_t kept = outlier_filter_.compute(matches, weights);
    if (normal_filter_ && kept > 0) {
      reading_normals_c.noalias() = Tc.linear().cast<float>() * reading_normals;
      normal_filter_->apply(matches, reading_normals_c, &reading_valid, *normals, valid, weights);
      kept = 0;
      for (float w : weights) kept += w > 0;
    }
    res.timing.outlier += ms_between(m1, Clock::now());
    return kept;
  };
  auto minimize = [&](bool solve) {
    const auto a = Clock::now();
    MinimizerOutput mo = minimizer_.minimize(in, solve);
    res.timing.minimizer += ms_between(a, Clock::now());
    return mo;
  };

  bool stopped = false;
  int it = 0;
  while (!stopped) {
    transform_reading(Tc);
    if (match_and_weigh() == 0) {
      res.stop_reason = StopReason::NoMatches;
      res.message = "no reading point has a reference point within max_distance " +
                    std::to_string(config_.matcher.max_distance) + " m";
      res.iterations = it;
      res.time_ms = elapsed();
      return res;
    }
    const MinimizerOutput mo = minimize(true);
    if (!mo.ok) {
      res.stop_reason = StopReason::TooFewPairs;
      res.message = mo.failure;
      res.iterations = it;
      res.time_ms = elapsed();
      return res;
    }
    if (tracing_) {
      IterationTrace tr;
      tr.step_translation = mo.delta.translation().norm();
      tr.step_rotation = rotation_angle(mo.delta.linear());
      tr.pairs_kept = mo.pairs;
      tr.mean_error = mo.weight_sum > 0 ? mo.weighted_abs_error / mo.weight_sum : 0;
      std::vector<float> ranges;
      float trim = 0;
      for (Eigen::Index i = 0; i < matches.reading_size(); ++i)
        for (int j = 0; j < matches.count[static_cast<size_t>(i)]; ++j)
          if (weights[static_cast<size_t>(i) * matches.knn + j] > 0) {
            trim = std::max(trim, matches.sq_distance[static_cast<size_t>(i) * matches.knn + j]);
            ranges.push_back(P.col(i).norm());
          }
      if (!ranges.empty()) {
        std::nth_element(ranges.begin(), ranges.begin() + static_cast<std::ptrdiff_t>(ranges.size() / 2), ranges.end());
        tr.kept_median_range = ranges[ranges.size() / 2];
      }
      tr.trim_distance = std::sqrt(trim);
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(about_sensor(mo.normal_matrix, Tc.translation()),
                                                        Eigen::EigenvaluesOnly);
      tr.eigenvalues = es.eigenvalues();
      res.trace.push_back(tr);
    }
    Tc = mo.delta * Tc;
    // Keep the rotation orthonormal over many compositions.
    Tc.linear() = orthonormalized(Tc.linear());
    ++it;
    const Isometry3 T = center.inverse() * Tc;
    if (tracing_) res.trace.back().estimate = T;
    switch (checkers.check(T, it)) {
      case CheckStatus::Continue:
        break;
      case CheckStatus::Converged:
        res.stop_reason = StopReason::Converged;
        stopped = true;
        break;
      case CheckStatus::MaxIterations:
        res.stop_reason = StopReason::MaxIterations;
        res.message = "stopped by the counter checker after " + std::to_string(it) + " iterations";
        stopped = true;
        break;
      case CheckStatus::BoundExceeded: {
        std::ostringstream os;
        os << "the estimate moved " << checkers.last_translation_from_prior() << " m / "
           << checkers.last_rotation_from_prior() << " rad from the prior, beyond the bound checker's limits ("
           << config_.transformation_checkers.max_translation << " m / " << config_.transformation_checkers.max_rotation
           << " rad)";
        res.stop_reason = StopReason::BoundExceeded;
        res.message = os.str();
        res.iterations = it;
        res.transform = prior;  // a rejected estimate is not returned as if usable
        res.time_ms = elapsed();
        return res;
      }
      case CheckStatus::NotFinite:
        res.stop_reason = StopReason::NotFinite;
        res.message = "the estimate became non-finite";
        res.iterations = it;
        res.transform = prior;
        res.time_ms = elapsed();
        return res;
    }
  }
  res.iterations = it;
  res.converged = res.stop_reason == StopReason::Converged;
  res.transform = center.inverse() * Tc;

  // Diagnostics at the solution: one more matching pass, errors and normal matrix without an update.
  transform_reading(Tc);
  match_and_weigh();
  const MinimizerOutput at = minimize(false);
  res.pairs = at.pairs;
  res.residual = at.weight_sum > 0 ? at.weighted_abs_error / at.weight_sum : 0.0;
  std::size_t paired_points = 0, overlapping_points = 0;
  const float overlap_sq = static_cast<float>(config_.overlap_distance * config_.overlap_distance);
  for (Eigen::Index i = 0; i < matches.reading_size(); ++i) {
    float nearest = std::numeric_limits<float>::infinity();
    bool paired = false;
    for (int j = 0; j < matches.count[static_cast<size_t>(i)]; ++j) {
      const std::size_t k = static_cast<size_t>(i) * matches.knn + j;
      nearest = std::min(nearest, matches.sq_distance[k]);
      paired = paired || weights[k] > 0;
    }
    paired_points += paired;
    overlapping_points += nearest <= overlap_sq;
  }
  res.paired_share = static_cast<double>(paired_points) / static_cast<double>(reading.size());
  res.overlap = static_cast<double>(overlapping_points) / static_cast<double>(reading.size());
  if (at.normal_matrix.size() > 0) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(about_sensor(at.normal_matrix, Tc.translation()));
    res.eigenvalues = es.eigenvalues();
    res.eigenvectors = es.eigenvectors();
  }
  if (res.converged) res.message = "converged after " + std::to_string(it) + " iterations";
  res.time_ms = elapsed();
  return res;
}

}  // namespace wiln::registration

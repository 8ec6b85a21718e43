#include "wiln/registration/matcher.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "wiln/core/error.hpp"

namespace wiln::registration {

std::size_t Matches::total_pairs() const {
  std::size_t n = 0;
  for (auto c : count) n += c;
  return n;
}

KdTreeMatcher::KdTreeMatcher(const MatcherOptions& options) : options_(options) {
  if (options.knn < 1 || options.knn > 64) throw ConfigError("matcher: knn must be in [1, 64]");
  if (!(options.max_distance > 0)) throw ConfigError("matcher: max_distance must be positive");
  if (options.epsilon < 0) throw ConfigError("matcher: epsilon must be ≥ 0");
  if (!(options.reuse_anchor_epsilon >= 0 && options.reuse_anchor_epsilon <= options.epsilon))
    throw ConfigError("matcher: reuse_anchor_epsilon must be in [0, epsilon]");
  if (!(options.reuse_margin >= 0)) throw ConfigError("matcher: reuse_margin must be ≥ 0");
  if (options.reuse_extra < 0) throw ConfigError("matcher: reuse_extra must be ≥ 0");
  // Automatic: with ε > 0 the k cached neighbours themselves leave slack (the certificate tolerates a move of
  // ≈ d_k/3 at ε = 1, docs/registration.md); an exact search needs a gap d_M − d_k, i.e. extra neighbours.
  const int extra = options.reuse_extra > 0 ? options.reuse_extra : (options.epsilon > 0 ? 0 : std::max(4, options.knn));
  m_ = std::min(options.knn + extra, 255);
}

void KdTreeMatcher::reset() {
  std::fill(cache_bound_.begin(), cache_bound_.end(), 0.0f);
  have_previous_ = false;
}

void KdTreeMatcher::match(const KdTree& tree, const Eigen::Matrix3Xf& reading, Matches& out) {
  const Eigen::Index n = reading.cols();
  const int k = options_.knn;
  const bool reuse = options_.reuse_neighbours;
  const int m = reuse ? m_ : k;
  const float dmax = static_cast<float>(options_.max_distance);
  const float dmax2 = dmax * dmax;
  const float radius = reuse ? dmax + static_cast<float>(options_.reuse_margin) : dmax;
  const float eps = static_cast<float>(options_.epsilon);
  const float anchor_eps = static_cast<float>(options_.reuse_anchor_epsilon);
  // Float rounding of the distances: the certificate is checked with a relative margin well above it.
  const float inv_1eps = (1.0f + 1e-5f) / (1.0f + eps);
  const KdTree::Points& P = tree.points();
  const float inv_1aeps = 1.0f / (1.0f + anchor_eps);
  const float max_step2 = static_cast<float>(options_.reuse_max_step * options_.reuse_max_step);
  const bool have_previous = have_previous_;

  out.knn = k;
  out.reference.resize(static_cast<size_t>(n) * k);
  out.sq_distance.resize(static_cast<size_t>(n) * k);
  out.count.resize(static_cast<size_t>(n));

  if (static_cast<Eigen::Index>(cache_bound_.size()) != n) {
    have_previous_ = false;
    anchor_.resize(3, n);
    cache_idx_.assign(static_cast<size_t>(n) * m, 0);
    cache_d2_.assign(static_cast<size_t>(n) * m, 0.0f);
    cache_count_.assign(static_cast<size_t>(n), 0);
    cache_bound_.assign(static_cast<size_t>(n), 0.0f);
  }

  std::atomic<std::int64_t> searches{0}, reused{0};
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, n, 256), [&](const tbb::blocked_range<Eigen::Index>& r) {
    std::int64_t local_search = 0, local_reuse = 0;
    for (Eigen::Index i = r.begin(); i != r.end(); ++i) {
      const size_t si = static_cast<size_t>(i);
      const Eigen::Vector3f p = reading.col(i);
      std::uint32_t* ci = cache_idx_.data() + si * m;
      float* cd = cache_d2_.data() + si * m;
      std::uint32_t* oi = out.reference.data() + si * k;
      float* od = out.sq_distance.data() + si * k;
      if (!p.allFinite()) {
        out.count[si] = 0;
        cache_bound_[si] = 0.0f;
        continue;
      }

      int found = 0;
      bool answered = false;
      if (reuse && cache_bound_[si] > 0.0f) {
        const float delta = (p - anchor_.col(i)).norm();
        if (delta < cache_bound_[si]) {
          // Re-rank the cached candidates by their exact distance to p (insertion into k sorted slots).
          const int cnt = cache_count_[si];
          for (int j = 0; j < cnt; ++j) {
            const float d = (P.col(ci[j]) - p).squaredNorm();
            if (d < dmax2) found = insert_sorted(d, ci[j], od, oi, found, k);
          }
          const float w = found == k ? std::sqrt(od[k - 1]) : dmax;
          answered = cache_bound_[si] - delta >= w * inv_1eps;
        }
      }
      if (answered) {
        ++local_reuse;
      } else if (reuse && have_previous && (p - previous_.col(i)).squaredNorm() > max_step2) {
        // Still taking large steps: a plain n_m search, no cache (it would not survive the next step).
        ++local_search;
        found = tree.knn(p.data(), k, dmax, eps, oi, od);
        cache_bound_[si] = 0.0f;
      } else if (reuse) {
        ++local_search;
        const int got = tree.knn(p.data(), m, radius, anchor_eps, ci, cd);
        cache_count_[si] = static_cast<std::uint8_t>(got);
        anchor_.col(i) = p;
        // Every uncached point is at least this far from the anchor: the search skips a subtree only when
        // (1+ε_a)·its distance exceeds the worst kept (the M-th, or R while fewer were found). Float
        // rounding: shaved by 1e-5.
        const float bound = (got == m ? std::sqrt(cd[m - 1]) : radius) * inv_1aeps * (1.0f - 1e-5f);
        cache_bound_[si] = std::max(bound, std::numeric_limits<float>::min());
        found = 0;
        for (int j = 0; j < got && found < k; ++j) {
          if (cd[j] >= dmax2) break;
          oi[found] = ci[j];
          od[found] = cd[j];
          ++found;
        }
      } else {
        ++local_search;
        found = tree.knn(p.data(), k, dmax, eps, oi, od);
      }
      out.count[si] = static_cast<std::uint8_t>(found);
    }
    searches += local_search;
    reused += local_reuse;
  });
  if (reuse) {
    previous_ = reading;
    have_previous_ = true;
  }
  stats_.searches = searches.load();
  stats_.reused = reused.load();
}

}  // namespace wiln::registration

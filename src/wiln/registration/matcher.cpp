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
  const int extra = options.reuse_extra > 0 ? options.reuse_extra : std::max(4, options.knn);
  m_ = std::min(options.knn + extra, 255);
}

void KdTreeMatcher::reset() {
  cache_valid_.assign(cache_valid_.size(), 0);
  have_previous_ = false;
}

void KdTreeMatcher::match(const KdTree& tree, const Eigen::Matrix3Xf& reading, Matches& out) {
  const Eigen::Index n = reading.cols();
  const int k = options_.knn;
  const bool reuse = options_.reuse_neighbours;
  const int m = reuse ? m_ : k;
  const float dmax = static_cast<float>(options_.max_distance);
  const float dmax2 = dmax * dmax;
  const float margin = static_cast<float>(options_.reuse_margin);
  const float radius = reuse ? dmax + margin : dmax;
  const float eps = static_cast<float>(options_.epsilon);
  const KdTree::Points& P = tree.points();
  const float max_step2 = static_cast<float>(options_.reuse_max_step * options_.reuse_max_step);
  const bool have_previous = have_previous_;

  out.knn = k;
  out.reference.resize(static_cast<size_t>(n) * k);
  out.sq_distance.resize(static_cast<size_t>(n) * k);
  out.count.resize(static_cast<size_t>(n));

  if (static_cast<Eigen::Index>(cache_valid_.size()) != n) {
    have_previous_ = false;
    anchor_.resize(3, n);
    cache_idx_.assign(static_cast<size_t>(n) * m, 0);
    cache_d2_.assign(static_cast<size_t>(n) * m, 0.0f);
    cache_count_.assign(static_cast<size_t>(n), 0);
    cache_valid_.assign(static_cast<size_t>(n), 0);
  }

  std::atomic<std::int64_t> searches{0}, reused{0};
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, n, 256), [&](const tbb::blocked_range<Eigen::Index>& r) {
    std::int64_t local_search = 0, local_reuse = 0;
    for (Eigen::Index i = r.begin(); i != r.end(); ++i) {
      const Eigen::Vector3f p = reading.col(i);
      std::uint32_t* ci = cache_idx_.data() + static_cast<size_t>(i) * m;
      float* cd = cache_d2_.data() + static_cast<size_t>(i) * m;
      std::uint32_t* oi = out.reference.data() + static_cast<size_t>(i) * k;
      float* od = out.sq_distance.data() + static_cast<size_t>(i) * k;
      if (!p.allFinite()) {
        out.count[static_cast<size_t>(i)] = 0;
        cache_valid_[static_cast<size_t>(i)] = 0;
        continue;
      }

      bool can_reuse = false;
      if (reuse && cache_valid_[static_cast<size_t>(i)]) {
        const float delta = (p - anchor_.col(i)).norm();
        const int cnt = cache_count_[static_cast<size_t>(i)];
        if (cnt == m) {
          // Full cache: the n_m nearest of p are cached when d_M − d_{n_m} > 2δ.
          can_reuse = std::sqrt(cd[m - 1]) - std::sqrt(cd[k - 1]) > 2.0f * delta;
        } else {
          // Cache holds every point within R of the anchor: exact while the ball of radius d_max around p
          // stays inside it.
          can_reuse = delta <= margin;
        }
      }

      int found = 0;
      if (can_reuse) {
        ++local_reuse;
        const int cnt = cache_count_[static_cast<size_t>(i)];
        // Re-rank the cached candidates by their exact distance to p (insertion into k sorted slots).
        for (int j = 0; j < cnt; ++j) {
          const float d = (P.col(ci[j]) - p).squaredNorm();
          if (d < dmax2) found = insert_sorted(d, ci[j], od, oi, found, k);
        }
      } else if (reuse && have_previous && (p - previous_.col(i)).squaredNorm() > max_step2) {
        // Still taking large steps: a plain n_m search, no cache.
        ++local_search;
        found = tree.knn(p.data(), k, dmax, eps, oi, od);
        cache_valid_[static_cast<size_t>(i)] = 0;
      } else {
        ++local_search;
        const int got = tree.knn(p.data(), m, radius, eps, ci, cd);
        cache_count_[static_cast<size_t>(i)] = static_cast<std::uint8_t>(got);
        anchor_.col(i) = p;
        cache_valid_[static_cast<size_t>(i)] = reuse ? 1 : 0;
        for (int j = 0; j < got && found < k; ++j) {
          if (cd[j] >= dmax2) break;
          oi[found] = ci[j];
          od[found] = cd[j];
          ++found;
        }
      }
      out.count[static_cast<size_t>(i)] = static_cast<std::uint8_t>(found);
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

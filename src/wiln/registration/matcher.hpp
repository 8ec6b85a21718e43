#pragma once
// kd-tree matcher (report §3.2, Table 1: n_m = 7, ε = 1, d_max = 2.0 m; ALGORITHMS.md §1): for every reading
// point, its n_m nearest reference points closer than d_max; each neighbour is a separate pair.
//
// Neighbour reuse. A full kNN search at every ICP iteration is the cost that dominates registration, yet
// after the first iterations each reading point moves by millimetres. The matcher therefore keeps, per
// reading point, the M = n_m + extra nearest reference points of an *anchor* position p₀ and their sorted
// distances d₁ ≤ … ≤ d_M. At a new position p₁ with δ = ‖p₁ − p₀‖, the triangle inequality gives: every one
// of the first n_m cached points is within d_{n_m} + δ of p₁, and every uncached point is at least d_M − δ
// away. So when d_M − d_{n_m} > 2δ the n_m nearest neighbours of p₁ are among the cached M, and re-ranking
// those M by their exact distance to p₁ returns exactly what a fresh search would (with ε = 0; with ε > 0
// the cached set is the approximate one). When fewer than M points lay within the search radius
// R = d_max + margin, the cache holds every point within R, and it stays exact while δ ≤ margin.
// Otherwise the point is searched again and re-anchored. tests/registration checks equality against fresh
// searches; BENCHMARKS.md measures the saving.
#include <cstdint>
#include <vector>

#include "wiln/registration/kdtree.hpp"

namespace wiln::registration {

struct MatcherOptions {
  int knn = 7;                // n_m
  double epsilon = 1.0;       // ε (libnabo semantics)
  double max_distance = 2.0;  // d_max, metres
  bool reuse_neighbours = true;
  int reuse_extra = 0;            // M − n_m; 0 = automatic (max(4, n_m))
  double reuse_margin = 0.5;      // R − d_max, metres
  // A point that moved more than this in the last iteration is searched for its n_m neighbours only, without
  // building the cache: the next step would likely break the certificate anyway (large early ICP steps).
  double reuse_max_step = 0.05;   // metres
};

// Pairs for reading point i are at [i*knn, i*knn + count[i]) in `reference` / `sq_distance`.
struct Matches {
  int knn = 0;
  std::vector<std::uint32_t> reference;
  std::vector<float> sq_distance;
  std::vector<std::uint8_t> count;
  Eigen::Index reading_size() const { return static_cast<Eigen::Index>(count.size()); }
  std::size_t total_pairs() const;
};

struct MatcherStats {
  std::int64_t searches = 0;  // fresh kd-tree queries in the last match()
  std::int64_t reused = 0;    // points answered from the cache
};

class KdTreeMatcher {
 public:
  explicit KdTreeMatcher(const MatcherOptions& options);
  const MatcherOptions& options() const { return options_; }

  // Matches `reading` (3×N, already in the reference's centered frame) against the tree. Calls with the
  // same reading size reuse the cache; reset() forgets it (a new reading).
  void match(const KdTree& tree, const Eigen::Matrix3Xf& reading, Matches& out);
  void reset();
  const MatcherStats& stats() const { return stats_; }

 private:
  MatcherOptions options_;
  int m_ = 0;  // cached neighbours per point
  // Cache, per reading point: anchor position, M indices and squared distances from the anchor, count;
  // and the position at the previous match() (its step decides whether building the cache is worth it).
  Eigen::Matrix3Xf anchor_;
  Eigen::Matrix3Xf previous_;
  bool have_previous_ = false;
  std::vector<std::uint32_t> cache_idx_;
  std::vector<float> cache_d2_;
  std::vector<std::uint8_t> cache_count_;
  std::vector<std::uint8_t> cache_valid_;
  MatcherStats stats_;
};

}  // namespace wiln::registration

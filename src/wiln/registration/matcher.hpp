#pragma once
// kd-tree matcher (report §3.2, Table 1: n_m = 7, ε = 1, d_max = 2.0 m; ALGORITHMS.md §1): for every reading
// point, its n_m nearest reference points closer than d_max; each neighbour is a separate pair.
//
// Neighbour reuse (docs/registration.md, "Neighbour reuse"). A full kNN search per reading point per ICP
// iteration is what registration spends its time on, yet after the first iterations each reading point moves
// by millimetres. So the matcher keeps, per reading point, the M = n_m + extra nearest reference points of an
// *anchor* position p₀, found by a search with approximation ε_a (reuse_anchor_epsilon, 0 = exact) within
// R = d_max + margin, and a lower bound B on the distance from p₀ of every point *not* cached:
// B = d_M / (1+ε_a) when M points were found, R / (1+ε_a) otherwise (the search's own pruning rule).
//
// What a fresh search guarantees (libnabo's ε, and nanoflann's pruning with the result bounded by d_max):
// with W = the k-th returned distance when k were found, else d_max, every point not returned is at least
// W / (1+ε) away. At a new position p with δ = ‖p − p₀‖, re-ranking the cached points gives k candidates
// and their W'; every uncached point is at least B − δ away (triangle inequality), so the re-ranked answer
// carries the same guarantee as a fresh search exactly when B − δ ≥ W' / (1+ε). That is checked per point,
// per iteration; otherwise the point is searched again and re-anchored. With ε = 0 the answer is the exact
// kNN (what a fresh exact search returns, up to ties); with ε > 0 it is an answer a fresh search is allowed
// to give. tests/registration checks both against brute force.
#include <cstdint>
#include <vector>

#include "wiln/registration/kdtree.hpp"

namespace wiln::registration {

struct MatcherOptions {
  int knn = 7;                // n_m
  double epsilon = 1.0;       // ε (libnabo semantics)
  double max_distance = 2.0;  // d_max, metres
  bool reuse_neighbours = true;
  int reuse_extra = 0;            // M − n_m; 0 = automatic: none when ε > 0, max(4, n_m) when ε = 0
  double reuse_margin = 0.5;      // R − d_max, metres
  double reuse_anchor_epsilon = 0.0;  // ε_a of the anchor searches (≤ ε); 0 = exact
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
  // Cache, per reading point: anchor position, M indices and squared distances from the anchor, count,
  // the bound B on uncached points (0 = no cache); and the position at the previous match() (its step
  // decides whether building the cache is worth it).
  Eigen::Matrix3Xf anchor_;
  std::vector<float> cache_bound_;
  Eigen::Matrix3Xf previous_;
  bool have_previous_ = false;
  std::vector<std::uint32_t> cache_idx_;
  std::vector<float> cache_d2_;
  std::vector<std::uint8_t> cache_count_;
  MatcherStats stats_;
};

}  // namespace wiln::registration

#pragma once
// Incremental surface normals of the map (report §3.3 post filter 1; ALGORITHMS.md §2). A normal is the
// smallest-eigenvalue eigenvector of the covariance of the point's n_n nearest map points (itself included,
// registration::plane_normal), oriented toward the sensor that observed the point; degenerate neighbourhoods
// are flagged (normal_valid = 0, normal = the observation direction), never NaN.
//
// Only what changed is recomputed: new points, and old points whose neighbourhood changed. Each point keeps the
// distance r_k to its n_n-th neighbour (normals.max_distance when it had fewer); a point inserted or removed at x
// changes the neighbourhood of exactly the points m with ‖m − x‖ ≤ r_k(m) — those are found through each block's
// largest r_k and marked kDirty (mark_changed_neighbourhoods), then recomputed (update_normals).
#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "wiln/mapping/local_map.hpp"
#include "wiln/mapping/mapping_config.hpp"

namespace wiln::mapping {

struct NormalStats {
  std::int64_t computed = 0, degenerate = 0, dirty_marked = 0;
  std::int64_t single_searches = 0;  // normals whose neighbours needed a search of their own (sparse or inexact)
};

// Marks kDirty every indexed, not-new point whose neighbourhood radius reaches one of `changed` (positions
// inserted or removed); adds the blocks holding such points to `pending` (Block::normals_pending guards
// duplicates). Call after LocalMap::commit().
std::int64_t mark_changed_neighbourhoods(LocalMap& map, std::span<const Eigen::Vector3f> changed,
                                         const NormalOptions& options, std::vector<Block*>& pending);

// Recomputes the normals of the kNew / kDirty points of `pending` (clears those flags and normals_pending, and
// refreshes each block's max_knn_radius; sets MapPoint::isolated). `typical_spacing` (ρ) seeds the first search
// radius and scales isolation (3ρ).
NormalStats update_normals(LocalMap& map, std::span<Block* const> pending, const NormalOptions& options,
                           float typical_spacing);

}  // namespace wiln::mapping

#pragma once
// Incremental surface normals of the map (report §3.3 post filter 1; ALGORITHMS.md §2). A normal is the
// smallest-eigenvalue eigenvector of the covariance of the point's n_n nearest map points (itself included,
// registration::plane_normal), oriented toward the sensor that observed the point; degenerate neighbourhoods
// are flagged (normal_valid = 0, normal = the observation direction), never NaN.
//
// Only what changed is recomputed: new points, and old points whose neighbourhood changed. Each point keeps the
// distance r_k to its n_n-th neighbour (normals.max_distance when it had fewer); a point inserted or removed at x
// changes the neighbourhood of exactly the points m with ‖m − x‖ ≤ r_k(m) — those are found through each block's
// largest r_k and marked kDirty (mark_changed_neighbourhoods), then recomputed (update_normals) — new points at
// once, dirty ones up to normals.recompute_delay updates later (one recomputation however often they were dirtied
// meanwhile).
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

// Which flagged points get their normal at map update `now`: the new ones, and the old ones dirtied at least
// `delay` updates earlier (MapPoint::dirty_since holds now mod 256; delays are ≤ 64). `delay` 0: all.
struct Due {
  std::uint64_t now = 0;
  int delay = 0;
  bool operator()(const MapPoint& m) const {
    if (m.flags & MapPoint::kNew) return true;
    return (m.flags & MapPoint::kDirty) && age(m) >= delay;
  }
  int age(const MapPoint& m) const { return static_cast<std::uint8_t>(static_cast<std::uint8_t>(now) - m.dirty_since); }
};

// Marks kDirty, with dirty_since = due.now, every indexed point not already flagged whose neighbourhood radius
// reaches one of `changed` (positions inserted or removed); their blocks become due due.delay updates later at
// the latest. Call after LocalMap::commit().
std::int64_t mark_changed_neighbourhoods(LocalMap& map, std::span<const Eigen::Vector3f> changed,
                                         const NormalOptions& options, const Due& due);

// The blocks with a normal due at update `now` (Block::normals_due ≤ now).
std::vector<Block*> pending_blocks(LocalMap& map, std::uint64_t now);

// Recomputes the normals of the due points of `pending` (clears their flags; sets MapPoint::isolated), refreshes
// each block's max_knn_radius and sets its normals_due from the points left waiting. `typical_spacing` (ρ) seeds
// the first search radius and scales isolation (3ρ).
NormalStats update_normals(LocalMap& map, std::span<Block* const> pending, const NormalOptions& options,
                           float typical_spacing, Due due = {});

// Old points whose normal waits (the sum of Block::normals_waiting).
std::int64_t normals_waiting(const LocalMap& map);

}  // namespace wiln::mapping

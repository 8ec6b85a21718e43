#include "wiln/mapping/map_normals.hpp"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "wiln/registration/surface_normals.hpp"

namespace wiln::mapping {

namespace {
constexpr float kRadiusSlack = 1.0001f;
}  // namespace

std::int64_t mark_changed_neighbourhoods(LocalMap& map, std::span<const Eigen::Vector3f> changed,
                                         const NormalOptions& options, const Due& due) {
  const auto since = static_cast<std::uint8_t>(due.now);
  const std::uint64_t due_at = due.now + static_cast<std::uint64_t>(std::max(due.delay, 0));
  const int n = map.geometry().voxels_per_block;
  const float reach = static_cast<float>(options.max_distance);  // no r_k exceeds it
  std::int64_t marked = 0;
  for (const Eigen::Vector3f& x : changed) {
    map.for_each_run_in_ball(
        x, reach * kRadiusSlack,
        [&](Block& b, Eigen::Vector3i& lo, Eigen::Vector3i& hi, float& ball) {
          // r_k is √ of the k-th squared distance, rounded: widened by kRadiusSlack so that removing the k-th
          // neighbour itself (at exactly r_k) still marks the point. Marking one too many only recomputes it.
          const float r = std::min(b.max_knn_radius, reach) * kRadiusSlack;
          if (b.indexed == 0 || b.box.exteriorDistance(x) > r) return false;
          // Only the voxels within this block's largest neighbourhood radius of x can hold an affected point.
          const Eigen::Vector3i base = b.index * n;
          lo = lo.cwiseMax(map.voxel_of(x - Eigen::Vector3f::Constant(r)) - base);
          hi = hi.cwiseMin(map.voxel_of(x + Eigen::Vector3f::Constant(r)) - base);
          ball = r;
          return true;
        },
        [&](Block& b, std::uint32_t first, std::uint32_t last) {
          bool any = false;
          std::int64_t newly = 0;
          for (std::uint32_t i = first; i < last; ++i) {
            MapPoint& m = b.points[i];
            if (m.flags & (MapPoint::kNew | MapPoint::kDirty)) continue;
            const float rk = m.knn_radius * kRadiusSlack;
            if ((m.position - x).squaredNorm() <= rk * rk) {
              m.flags |= MapPoint::kDirty;
              m.dirty_since = since;
              ++marked;
              ++newly;
              any = true;
            }
          }
          if (any) {
            b.normals_due = std::min(b.normals_due, due_at);
            ++b.cell->version;  // its stored copy (if any) now holds a stale normal: write it again
          }
          b.normals_waiting += static_cast<std::uint32_t>(newly);
          return true;
        });
  }
  return marked;
}

std::int64_t normals_waiting(const LocalMap& map) {
  std::int64_t n = 0;
  map.for_each_cell([&](const Cell& cell) {
    for (const std::uint32_t bi : cell.occupied) n += cell.blocks[bi]->normals_waiting;
  });
  return n;
}

std::vector<Block*> pending_blocks(LocalMap& map, std::uint64_t now) {
  std::vector<Block*> out;
  map.for_each_cell([&](Cell& cell) {
    for (const std::uint32_t bi : cell.occupied)
      if (Block* b = cell.blocks[bi].get(); b->normals_due <= now) out.push_back(b);
  });
  return out;
}

namespace {

// The normal of m from its neighbours (positions relative to m), oriented toward its sensor; flags it degenerate
// when the neighbourhood defines no plane.
void set_normal(MapPoint& m, const Neighbours& nb, int k, float max_d, float isolation2, double min_ratio,
                std::vector<Eigen::Matrix3Xf>& buffers, NormalStats& st) {
  Eigen::Matrix3Xf& nbh = buffers[static_cast<std::size_t>(nb.count)];
  for (int j = 0; j < nb.count; ++j) nbh.col(j) = nb.point[static_cast<std::size_t>(j)]->position - m.position;
  const auto normal = registration::plane_normal(nbh, min_ratio);
  if (normal) {
    m.normal = normal->dot(m.observation) < 0 ? Eigen::Vector3f(-*normal) : *normal;
    m.normal_valid = 1;
  } else {
    m.normal = m.observation;
    m.normal_valid = 0;
    ++st.degenerate;
  }
  m.knn_radius = nb.count == k ? std::sqrt(nb.sq_distance[static_cast<std::size_t>(k - 1)]) : max_d;
  m.isolated = nb.count < 3 || nb.sq_distance[2] > isolation2;
  m.flags &= static_cast<std::uint8_t>(~(MapPoint::kNew | MapPoint::kDirty));
  ++st.computed;
}

}  // namespace

NormalStats update_normals(LocalMap& map, std::span<Block* const> pending, const NormalOptions& options,
                           float typical_spacing, Due due) {
  const int k = options.knn;
  const float max_d = static_cast<float>(options.max_distance);
  // Expected k-th neighbour distance on a surface sampled every ρ: √(k/π)·ρ.
  const float first_guess = std::sqrt(static_cast<float>(k) / 3.14159265f) * typical_spacing * 1.1f;
  const float isolation2 = 9.0f * typical_spacing * typical_spacing;  // (3ρ)²
  const GridGeometry& g = map.geometry();
  const int n = g.voxels_per_block;
  const float s = static_cast<float>(g.voxel_size);
  const float batch_radius = 2.0f * s;  // neighbourhoods gathered per voxel up to this radius
  auto flagged = [&](const MapPoint& m) { return due(m); };
  auto guess = [&](const MapPoint& m) {
    return (m.flags & MapPoint::kDirty) && m.knn_radius > 0 ? m.knn_radius * 1.05f + 1e-4f : first_guess;
  };

  struct Scratch {
    Neighbours nb;
    std::vector<Eigen::Matrix3Xf> buffers;  // one per neighbourhood size: plane_normal takes a Matrix3Xf
    std::vector<const MapPoint*> cand;
    std::vector<MapPoint*> sparse;
    std::vector<float> cx, cy, cz;
    NormalStats st;
  };
  tbb::enumerable_thread_specific<Scratch> scratch([&] {
    Scratch sc;
    sc.nb.sq_distance.resize(static_cast<std::size_t>(k));
    sc.nb.point.resize(static_cast<std::size_t>(k));
    sc.buffers.resize(static_cast<std::size_t>(k) + 1);
    for (int c = 0; c <= k; ++c) sc.buffers[static_cast<std::size_t>(c)].resize(3, c);
    return sc;
  });

  // Blocks in parallel: a normal reads neighbour positions only and writes its own point.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pending.size(), 4), [&](const tbb::blocked_range<std::size_t>& r) {
    Scratch& sc = scratch.local();
    Neighbours& nb = sc.nb;
    // Candidates: every indexed point in [lo, hi] (and possibly more), as arrays.
    auto gather = [&](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
      sc.cand.clear();
      sc.cx.clear();
      sc.cy.clear();
      sc.cz.clear();
      map.for_each_in_box(lo, hi, [&](const MapPoint& q) {
        sc.cand.push_back(&q);
        sc.cx.push_back(q.position.x());
        sc.cy.push_back(q.position.y());
        sc.cz.push_back(q.position.z());
      });
    };
    // The normal of m from the candidates, which hold every point within R of m.
    auto search_candidates = [&](MapPoint& m, float R) {
      const std::size_t C = sc.cand.size();
      const float px = m.position.x(), py = m.position.y(), pz = m.position.z();
      nb.count = 0;
      float worst = max_d * max_d;
      for (std::size_t c = 0; c < C; ++c) {
        const float dx = sc.cx[c] - px, dy = sc.cy[c] - py, dz = sc.cz[c] - pz;
        const float d2 = dx * dx + dy * dy + dz * dz;
        if (d2 > worst || (nb.count == k && d2 >= worst)) continue;
        nb.insert(d2, sc.cand[c], k);
        if (nb.count == k) worst = nb.sq_distance[static_cast<std::size_t>(k - 1)];
      }
      // Exact when the k-th neighbour is within R (everything within R was gathered), or when R covers
      // max_distance; otherwise search this point on its own.
      const bool exact = (nb.count == k && nb.sq_distance[static_cast<std::size_t>(k - 1)] <= R * R) || R >= max_d;
      if (!exact) {
        ++sc.st.single_searches;
        map.knn(m.position, k, max_d, R, nb);
      }
      set_normal(m, nb, k, max_d, isolation2, options.min_planarity_ratio, sc.buffers, sc.st);
    };
    for (std::size_t bi = r.begin(); bi != r.end(); ++bi) {
      Block* b = pending[bi];
      // The flagged points of one voxel share one candidate gathering: every point within R of any point of
      // the voxel lies in the voxel's box grown by R.
      std::uint32_t i = 0;
      while (i < b->indexed) {
        const std::uint16_t v = b->points[i].voxel;
        std::uint32_t j = i;
        float R = 0;
        bool any = false;
        for (; j < b->indexed && b->points[j].voxel == v; ++j)
          if (flagged(b->points[j])) {
            any = true;
            const float gj = guess(b->points[j]);
            if (gj <= batch_radius) R = std::max(R, gj);
          }
        if (!any) {
          i = j;
          continue;
        }
        // Points of sparse neighbourhoods (a larger radius) are searched apart: one of them must not make
        // every point of the voxel scan a metre-wide box.
        R = std::min(std::max(R, first_guess), std::min(batch_radius, max_d));
        bool dense = false;
        for (std::uint32_t t = i; t < j && !dense; ++t) dense = flagged(b->points[t]) && guess(b->points[t]) <= R;
        if (!dense) {
          for (std::uint32_t t = i; t < j; ++t)
            if (flagged(b->points[t])) sc.sparse.push_back(&b->points[t]);
          i = j;
          continue;
        }
        const int lx = v / (n * n), ly = (v / n) % n, lz = v % n;
        const Eigen::Vector3f lo = ((b->index * n + Eigen::Vector3i(lx, ly, lz)).cast<float>() * s).array() - R;
        const Eigen::Vector3f hi = lo + Eigen::Vector3f::Constant(s + 2 * R);
        gather(lo, hi);
        for (std::uint32_t t = i; t < j; ++t) {
          MapPoint& m = b->points[t];
          if (!flagged(m)) continue;
          if (guess(m) > R) {
            sc.sparse.push_back(&m);  // searched below
            continue;
          }
          search_candidates(m, R);
        }
        i = j;
      }
      // Sparse neighbourhoods (radius guess above the voxel batch's): a search of their own each (sharing a
      // gathering between nearby sparse points measured no faster).
      for (MapPoint* m : sc.sparse) {
        ++sc.st.single_searches;
        map.knn(m->position, k, max_d, guess(*m), nb);
        set_normal(*m, nb, k, max_d, isolation2, options.min_planarity_ratio, sc.buffers, sc.st);
      }
      sc.sparse.clear();
      float mx = 0;
      std::int64_t waiting = 0;
      std::uint64_t next = Block::kNoNormalDue;
      for (std::uint32_t t = 0; t < b->indexed; ++t) {
        const MapPoint& m = b->points[t];
        mx = std::max(mx, m.knn_radius);
        if (m.flags & MapPoint::kDirty) {  // not due yet (due ones were just computed)
          ++waiting;
          next = std::min(next, due.now + static_cast<std::uint64_t>(std::max(due.delay - due.age(m), 1)));
        }
      }
      b->max_knn_radius = mx;
      b->normals_due = next;
      b->normals_waiting = static_cast<std::uint32_t>(waiting);
    }
  });
  // A computed normal changes its cell (checkpoints and unloads write changed cells): one bump per block, here,
  // since blocks of one cell ran in parallel.
  for (Block* b : pending) ++b->cell->version;
  NormalStats st;
  for (const Scratch& sc : scratch) {
    st.computed += sc.st.computed;
    st.degenerate += sc.st.degenerate;
    st.single_searches += sc.st.single_searches;
  }
  return st;
}

}  // namespace wiln::mapping

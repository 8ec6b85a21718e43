#include "wiln/mapping/map_normals.hpp"

#include <algorithm>
#include <cmath>

#include "wiln/registration/surface_normals.hpp"

namespace wiln::mapping {

std::int64_t mark_changed_neighbourhoods(LocalMap& map, std::span<const Eigen::Vector3f> changed,
                                         const NormalOptions& options, std::vector<Block*>& pending) {
  const int n = map.geometry().voxels_per_block;
  const float reach = static_cast<float>(options.max_distance);  // no r_k exceeds it
  std::int64_t marked = 0;
  for (const Eigen::Vector3f& x : changed) {
    const Eigen::Vector3i vmin = map.voxel_of(x - Eigen::Vector3f::Constant(reach));
    const Eigen::Vector3i vmax = map.voxel_of(x + Eigen::Vector3f::Constant(reach));
    const Eigen::Vector3i bmin(floor_div(vmin.x(), n), floor_div(vmin.y(), n), floor_div(vmin.z(), n));
    const Eigen::Vector3i bmax(floor_div(vmax.x(), n), floor_div(vmax.y(), n), floor_div(vmax.z(), n));
    for (int bx = bmin.x(); bx <= bmax.x(); ++bx)
      for (int by = bmin.y(); by <= bmax.y(); ++by)
        for (int bz = bmin.z(); bz <= bmax.z(); ++bz) {
          Block* b = map.find_block(Eigen::Vector3i(bx, by, bz));
          if (!b || b->indexed == 0) continue;
          const float r = std::min(b->max_knn_radius, reach);
          if (b->box.exteriorDistance(x) > r) continue;
          // Only the voxels within this block's largest neighbourhood radius of x can hold an affected point.
          const Eigen::Vector3i lo = (map.voxel_of(x - Eigen::Vector3f::Constant(r)) - b->index * n).cwiseMax(0);
          const Eigen::Vector3i hi = (map.voxel_of(x + Eigen::Vector3f::Constant(r)) - b->index * n).cwiseMin(n - 1);
          bool hit = false;
          for (int vx = lo.x(); vx <= hi.x(); ++vx)
            for (int vy = lo.y(); vy <= hi.y(); ++vy)
              for (int vz = lo.z(); vz <= hi.z(); ++vz) {
                const auto [first, last] = b->voxel_range((vx * n + vy) * n + vz);
                for (std::uint32_t i = first; i < last; ++i) {
                  MapPoint& m = b->points[i];
                  if (m.flags & (MapPoint::kNew | MapPoint::kDirty)) continue;
                  if ((m.position - x).squaredNorm() <= m.knn_radius * m.knn_radius) {
                    m.flags |= MapPoint::kDirty;
                    ++marked;
                    hit = true;
                  }
                }
              }
          if (hit && !b->normals_pending) {
            b->normals_pending = true;
            pending.push_back(b);
          }
        }
  }
  return marked;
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
                           float typical_spacing) {
  NormalStats st;
  const int k = options.knn;
  const float max_d = static_cast<float>(options.max_distance);
  // Expected k-th neighbour distance on a surface sampled every ρ: √(k/π)·ρ.
  const float first_guess = std::sqrt(static_cast<float>(k) / 3.14159265f) * typical_spacing * 1.1f;
  const float isolation2 = 9.0f * typical_spacing * typical_spacing;  // (3ρ)²
  const GridGeometry& g = map.geometry();
  const int n = g.voxels_per_block;
  const float s = static_cast<float>(g.voxel_size);
  Neighbours nb;
  nb.sq_distance.resize(static_cast<std::size_t>(k));
  nb.point.resize(static_cast<std::size_t>(k));
  // One buffer per neighbourhood size: plane_normal takes a Matrix3Xf, and resizing one would reallocate.
  std::vector<Eigen::Matrix3Xf> buffers(static_cast<std::size_t>(k) + 1);
  for (int c = 0; c <= k; ++c) buffers[static_cast<std::size_t>(c)].resize(3, c);
  std::vector<const MapPoint*> cand;
  std::vector<float> cx, cy, cz;
  auto flagged = [](const MapPoint& m) { return (m.flags & (MapPoint::kNew | MapPoint::kDirty)) != 0; };
  auto guess = [&](const MapPoint& m) {
    return (m.flags & MapPoint::kDirty) && m.knn_radius > 0 ? m.knn_radius * 1.05f + 1e-4f : first_guess;
  };

  for (Block* b : pending) {
    // The flagged points of one voxel share one candidate gathering: every point within R of any point of the
    // voxel lies in the voxel's box grown by R.
    std::uint32_t i = 0;
    while (i < b->indexed) {
      const std::uint16_t v = b->points[i].voxel;
      std::uint32_t j = i;
      float R = 0;
      bool any = false;
      for (; j < b->indexed && b->points[j].voxel == v; ++j)
        if (flagged(b->points[j])) {
          any = true;
          R = std::max(R, guess(b->points[j]));
        }
      if (!any) {
        i = j;
        continue;
      }
      R = std::min(R, max_d);
      const int lx = v / (n * n), ly = (v / n) % n, lz = v % n;
      const Eigen::Vector3f lo = ((b->index * n + Eigen::Vector3i(lx, ly, lz)).cast<float>() * s).array() - R;
      const Eigen::Vector3f hi = lo + Eigen::Vector3f::Constant(s + 2 * R);
      cand.clear();
      cx.clear();
      cy.clear();
      cz.clear();
      map.for_each_in_box(lo, hi, [&](const MapPoint& q) {
        cand.push_back(&q);
        cx.push_back(q.position.x());
        cy.push_back(q.position.y());
        cz.push_back(q.position.z());
      });
      const std::size_t C = cand.size();
      for (std::uint32_t t = i; t < j; ++t) {
        MapPoint& m = b->points[t];
        if (!flagged(m)) continue;
        const float px = m.position.x(), py = m.position.y(), pz = m.position.z();
        const float max2 = max_d * max_d;
        nb.count = 0;
        float worst = max2;
        for (std::size_t c = 0; c < C; ++c) {
          const float dx = cx[c] - px, dy = cy[c] - py, dz = cz[c] - pz;
          const float d2 = dx * dx + dy * dy + dz * dz;
          if (d2 > worst || (nb.count == k && d2 >= worst)) continue;
          int q = nb.count < k ? nb.count : k - 1;
          while (q > 0 && nb.sq_distance[static_cast<std::size_t>(q - 1)] > d2) {
            nb.sq_distance[static_cast<std::size_t>(q)] = nb.sq_distance[static_cast<std::size_t>(q - 1)];
            nb.point[static_cast<std::size_t>(q)] = nb.point[static_cast<std::size_t>(q - 1)];
            --q;
          }
          nb.sq_distance[static_cast<std::size_t>(q)] = d2;
          nb.point[static_cast<std::size_t>(q)] = cand[c];
          if (nb.count < k) ++nb.count;
          if (nb.count == k) worst = nb.sq_distance[static_cast<std::size_t>(k - 1)];
        }
        // Exact when the k-th neighbour is within R (everything within R was gathered), or when R covers
        // max_distance; otherwise search this point on its own.
        const bool exact = (nb.count == k && nb.sq_distance[static_cast<std::size_t>(k - 1)] <= R * R) || R >= max_d;
        if (!exact) map.knn(m.position, k, max_d, R, nb);
        set_normal(m, nb, k, max_d, isolation2, options.min_planarity_ratio, buffers, st);
      }
      i = j;
    }
    b->normals_pending = false;
    float mx = 0;
    for (std::uint32_t t = 0; t < b->indexed; ++t) mx = std::max(mx, b->points[t].knn_radius);
    b->max_knn_radius = mx;
  }
  return st;
}

}  // namespace wiln::mapping

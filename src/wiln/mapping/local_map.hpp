#pragma once
// The local map 𝒢𝒬 in RAM (report §3.3): map points in the map frame 𝒢 with their normal, their probability of
// being dynamic and the direction toward the sensor that observed them, organised for the queries the mapper
// makes every scan without rebuilding anything global:
//
//   cell (v_s = 20 m, the voxel manager's unit, ALGORITHMS.md §5)
//     └ block (≈ 2 m; v_s / blocks_per_cell): one contiguous array of points, the unit of culling (dynamic
//       filter), copying (reference snapshots) and re-indexing
//         └ voxel (≈ 0.2 m ≥ 2ρ): points of a block are kept sorted by voxel, found through an occupancy
//           bitmap + rank (no hashing below the cell level)
//
// ρ checks and k-nearest-neighbour searches visit only the voxels that can hold an answer. New points go to
// the end of their block (its "tail", scanned linearly) and commit() re-sorts only the blocks that changed.
// One thread owns a LocalMap; reference_cloud() and to_cloud() only read and may run on another thread while
// the owner does not modify the map (the Mapper guards this with a shared mutex).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "wiln/core/point_cloud.hpp"
#include "wiln/store/map_database.hpp"

namespace wiln::mapping {

using store::CellKey;

struct CellKeyHash {
  std::size_t operator()(const CellKey& k) const {
    std::uint64_t h = static_cast<std::uint32_t>(k.i) * 0x9E3779B97F4A7C15ULL;
    h ^= static_cast<std::uint32_t>(k.j) * 0xC2B2AE3D27D4EB4FULL + (h << 6) + (h >> 2);
    h ^= static_cast<std::uint32_t>(k.k) * 0x165667B19E3779F9ULL + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h);
  }
};

// Cell / block / voxel sizes. The cell of a point is floor(x / v_s) per axis, computed as floor_div of its voxel
// index so that a point's voxel, block and cell always agree.
struct GridGeometry {
  double cell_size = 20.0;
  int blocks_per_cell = 10;   // per axis
  int voxels_per_block = 10;  // per axis
  double block_size = 2.0;
  double voxel_size = 0.2;
  // Blocks of ≈ 2 m; voxels of at least max(2ρ, 0.2 m) so that a ρ-ball touches at most 2 voxels per axis.
  static GridGeometry make(double cell_size, double rho);
  int voxels_per_cell() const { return blocks_per_cell * voxels_per_block; }
  Eigen::Vector3i voxel_of(const Eigen::Vector3f& p) const;
  CellKey cell_of_voxel(const Eigen::Vector3i& v) const;
  bool operator==(const GridGeometry&) const = default;
};

// Extent of supported coordinates: voxel indices must fit in 32 bits.
inline constexpr double kMaxCoordinate = 1.0e7;  // m

struct MapPoint {
  enum Flag : std::uint8_t { kNew = 1, kDirty = 2, kRemoved = 4 };
  Eigen::Vector3f position = Eigen::Vector3f::Zero();     // 𝒢
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();      // unit, toward the observing sensor
  Eigen::Vector3f observation = Eigen::Vector3f::UnitZ(); // unit, point → sensor that inserted it
  float probability_dynamic = 0.6f;
  // Distance to the n_n-th nearest neighbour when the normal was computed (normals.max_distance when it had
  // fewer): a point whose neighbourhood gains or loses a point within this radius needs a new normal.
  float knn_radius = 0.0f;
  std::uint16_t voxel = 0;  // local voxel index in its block
  std::uint8_t normal_valid = 0;
  std::uint8_t flags = 0;
  // Fewer than two other map points within 3ρ when the normal was computed (a snowflake, a stray return): the
  // dynamic filter treats its surface as unknown. Not stored in cells (recomputed with the normal).
  std::uint8_t isolated = 0;
  // The mapper's update count (mod 256) when the point was marked kDirty: its normal is recomputed
  // normals.recompute_delay updates later at the latest. Not stored (a stored pending point is marked instead).
  std::uint8_t dirty_since = 0;
};

// Population count without a libgcc call (the default x86-64 target has no POPCNT instruction).
inline std::uint32_t popcount64(std::uint64_t x) {
  x = x - ((x >> 1) & 0x5555555555555555ULL);
  x = (x & 0x3333333333333333ULL) + ((x >> 2) & 0x3333333333333333ULL);
  x = (x + (x >> 4)) & 0x0F0F0F0F0F0F0F0FULL;
  return static_cast<std::uint32_t>((x * 0x0101010101010101ULL) >> 56);
}

namespace detail {
// Measurement only (bench_mapping with WILN_BENCH_AB=1 alternates it sweep by sweep): true selects the query code
// as it was before the occupancy early-out of Block::run_range, the own-voxel-first ρ check and the column-bitmap
// walk, so that old and new are compared on the same sweeps of the same run. Same results either way; set it only
// between updates.
inline bool legacy_paths = false;
}  // namespace detail

struct Block {
  Eigen::Vector3i index = Eigen::Vector3i::Zero();  // global block coordinates
  struct Cell* cell = nullptr;                       // owner (stable: cells are held by pointer)
  std::vector<MapPoint> points;  // [0, indexed): sorted by voxel; [indexed, size): tail (this update's new points)
  std::uint32_t indexed = 0;
  std::vector<std::uint64_t> occupancy;   // one bit per voxel
  std::vector<std::uint32_t> word_rank;   // occupied voxels before each occupancy word
  std::vector<std::uint32_t> voxel_start; // first point of each occupied voxel (rank order), plus the end
  std::vector<std::uint64_t> columns;     // one bit per (x, y) voxel column holding points (bit x·n + y)
  Eigen::AlignedBox3f box;                // of the points (empty when none)
  // Local voxel bounds of the indexed points per axis (vlo > vhi when none): queries clip their voxel ranges
  // to them, so a thin surface (ground, a trunk) costs the voxels it occupies, not the block's.
  Eigen::Vector3i vlo = Eigen::Vector3i::Constant(1), vhi = Eigen::Vector3i::Constant(0);
  float max_knn_radius = 0.0f;            // max knn_radius over the points
  bool modified = false;                  // in LocalMap's modified list
  // The first map update (Mapper's count) at which one of its kNew / kDirty points is due for a normal;
  // kNoNormalDue when it holds none. Blocks not due are not visited.
  static constexpr std::uint64_t kNoNormalDue = ~std::uint64_t{0};
  std::uint64_t normals_due = kNoNormalDue;
  bool normals_pending() const { return normals_due != kNoNormalDue; }
  std::uint32_t normals_waiting = 0;  // its kDirty points (counted by rebuild, marking and update_normals)

  // Points of local voxel `v` in the indexed part: [first, second).
  std::pair<std::uint32_t, std::uint32_t> voxel_range(int v) const {
    const std::uint64_t word = occupancy[static_cast<std::size_t>(v >> 6)];
    const std::uint64_t bit = std::uint64_t{1} << (v & 63);
    if (!(word & bit)) return {0, 0};
    const std::uint32_t r =
        word_rank[static_cast<std::size_t>(v >> 6)] + popcount64(word & (bit - 1));
    return {voxel_start[r], voxel_start[r + 1]};
  }
  // Point range [first, last) covering the occupied voxels among v0 … v1 (consecutive local indices: a run of z
  // for fixed x, y), found by scanning the occupancy bits: empty voxels cost nothing. Points of those voxels
  // are contiguous (sorted by voxel).
  std::pair<std::uint32_t, std::uint32_t> run_range(int v0, int v1) const {
    // No occupied voxel among v0 … v1 — most (x, y) columns of a query box around a thin or sparse surface —
    // costs one or two word tests instead of two ranks (a software popcount each: the default target has no
    // POPCNT). Not under detail::legacy_paths, to measure it.
    if (!detail::legacy_paths && !any_occupied(v0, v1)) return {0, 0};
    // Rank of the first occupied voxel ≥ v0, and of the first > v1.
    auto rank_before = [&](int v) {  // occupied voxels with index < v
      const std::size_t w = static_cast<std::size_t>(v >> 6);
      if (w >= occupancy.size()) return static_cast<std::uint32_t>(voxel_start.size() - 1);
      const std::uint64_t bits = occupancy[w] & ((std::uint64_t{1} << (v & 63)) - 1);
      return word_rank[w] + popcount64(bits);
    };
    return {voxel_start[rank_before(v0)], voxel_start[rank_before(v1 + 1)]};
  }
  // Calls f(y) for each y in [y0, y1] whose column (x, y) holds points, in increasing y, until f returns false
  // (then returns false). Queries walk columns: in sparse places most of a query box is empty columns, which this
  // skips by bit scanning.
  template <class F>
  bool for_each_column(int x, int y0, int y1, int n, F&& f) const {
    const int c0 = x * n + y0, c1 = x * n + y1;
    for (int w = c0 >> 6; w <= (c1 >> 6); ++w) {
      std::uint64_t bits = columns[static_cast<std::size_t>(w)];
      if (w == (c0 >> 6)) bits &= ~std::uint64_t{0} << (c0 & 63);
      if (w == (c1 >> 6)) bits &= ~std::uint64_t{0} >> (63 - (c1 & 63));
      while (bits) {
        const int c = (w << 6) + __builtin_ctzll(bits);
        bits &= bits - 1;
        if (!f(c - x * n)) return false;
      }
    }
    return true;
  }
  // Whether a voxel among v0 … v1 (0 ≤ v0 ≤ v1 < voxels, v1 − v0 < 64) holds points.
  bool any_occupied(int v0, int v1) const {
    const std::size_t w0 = static_cast<std::size_t>(v0 >> 6), w1 = static_cast<std::size_t>(v1 >> 6);
    const int b0 = v0 & 63, b1 = v1 & 63;
    if (w0 == w1) return (occupancy[w0] >> b0) & (~std::uint64_t{0} >> (63 - (b1 - b0)));
    return (occupancy[w0] >> b0) != 0 || (occupancy[w1] & (~std::uint64_t{0} >> (63 - b1))) != 0;
  }
  // Sorts by voxel, drops kRemoved points, rebuilds the index, the box and max_knn_radius.
  void rebuild(int voxels_per_block);
};

struct Cell {
  CellKey key;
  std::vector<std::unique_ptr<Block>> blocks;  // blocks_per_cell³, null when empty
  std::vector<std::uint32_t> occupied;         // indices of the non-null blocks
  std::uint64_t version = 0;                   // bumped by every change (checkpoints write changed cells)
  std::int64_t points() const;
  Eigen::AlignedBox3f box() const;  // of the points
};

// Up to k neighbours, ascending distance.
struct Neighbours {
  int count = 0;
  std::vector<float> sq_distance;  // ascending; sized k by the search
  std::vector<const MapPoint*> point;
  // Inserts a candidate at squared distance d2 into the k best so far (sorted insertion; the caller has
  // checked that it beats the k-th when the list is full).
  void insert(float d2, const MapPoint* q, int k) {
    int j = count < k ? count : k - 1;
    while (j > 0 && sq_distance[static_cast<std::size_t>(j - 1)] > d2) {
      sq_distance[static_cast<std::size_t>(j)] = sq_distance[static_cast<std::size_t>(j - 1)];
      point[static_cast<std::size_t>(j)] = point[static_cast<std::size_t>(j - 1)];
      --j;
    }
    sq_distance[static_cast<std::size_t>(j)] = d2;
    point[static_cast<std::size_t>(j)] = q;
    if (count < k) ++count;
  }
};

class LocalMap {
 public:
  explicit LocalMap(const GridGeometry& geometry);
  LocalMap(const LocalMap&) = delete;
  LocalMap& operator=(const LocalMap&) = delete;

  const GridGeometry& geometry() const { return g_; }
  std::int64_t size() const { return points_; }
  std::size_t cell_count() const { return cells_.size(); }
  std::vector<CellKey> cell_keys() const;
  bool has_cell(const CellKey& key) const { return cells_.count(key) != 0; }
  const Cell* find_cell(const CellKey& key) const;
  Cell* find_cell(const CellKey& key);
  // Without the lookup cache: safe from another thread while the owner does not modify the map.
  const Cell* peek_cell(const CellKey& key) const {
    const auto it = cells_.find(key);
    return it == cells_.end() ? nullptr : it->second.get();
  }
  template <class F>
  void for_each_cell(F&& f) const {
    for (const auto& [key, cell] : cells_) f(*cell);
  }
  template <class F>
  void for_each_cell(F&& f) {
    for (auto& [key, cell] : cells_) f(*cell);
  }

  // Cells move in and out whole (voxel manager). attach() throws wiln::Error if the key is present.
  void attach(std::unique_ptr<Cell> cell);
  std::unique_ptr<Cell> detach(const CellKey& key);  // null when absent
  void clear();

  // Index arithmetic.
  Eigen::Vector3i voxel_of(const Eigen::Vector3f& p) const { return g_.voxel_of(p); }
  CellKey cell_of_voxel(const Eigen::Vector3i& v) const { return g_.cell_of_voxel(v); }
  CellKey cell_of(const Eigen::Vector3f& p) const { return cell_of_voxel(voxel_of(p)); }
  Eigen::AlignedBox3d cell_box(const CellKey& key) const;
  Block* find_block(const Eigen::Vector3i& block_index);
  const Block* find_block(const Eigen::Vector3i& block_index) const;

  // True when a point lies closer than `radius` to p (indexed points and tails).
  bool any_within(const Eigen::Vector3f& p, float radius) const;
  // The k nearest points within max_distance (indexed part only: call after commit()). `start_radius` is a
  // guess of the k-th distance (the search widens until it is exact).
  void knn(const Eigen::Vector3f& p, int k, float max_distance, float start_radius, Neighbours& out) const;
  // Calls f(MapPoint&) for every indexed point of the voxels that intersect the cube of half-side `radius`
  // around p (a superset of the points within radius: f tests the distance itself).
  template <class F>
  void for_each_near(const Eigen::Vector3f& p, float radius, F&& f) {
    for_each_in_box(p - Eigen::Vector3f::Constant(radius), p + Eigen::Vector3f::Constant(radius), f);
  }
  // Calls f(const MapPoint&) for every indexed point of the voxels that intersect the box [lo, hi].
  template <class F>
  void for_each_in_box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, F&& f) const;

  // The walk every voxel query shares. For each block with points that holds voxels of [vmin, vmax] (global
  // voxel indices), `clip(block, lo, hi)` gets the block-local voxel box, already cut to the block's occupied
  // bounds, and may narrow it or return false to skip the block; then, when the block has indexed points,
  // `run(block, first, last)` gets for each (x, y) column the contiguous range of its indexed points in the box,
  // and returns false to end the walk (for_each_run then returns false). Blocks are Block& when the map is not
  // const, so that a walk may change the points' flags.
  template <class Clip, class Run>
  bool for_each_run(const Eigen::Vector3i& vmin, const Eigen::Vector3i& vmax, Clip&& clip, Run&& run) const {
    return walk_runs<false>(*this, vmin, vmax, nullptr, clip, run);
  }
  template <class Clip, class Run>
  bool for_each_run(const Eigen::Vector3i& vmin, const Eigen::Vector3i& vmax, Clip&& clip, Run&& run) {
    return walk_runs<false>(*this, vmin, vmax, nullptr, clip, run);
  }
  // The same walk over the voxels that intersect the ball of `radius` around `center` (columns outside it are
  // skipped, each column's z run is cut to the ball): a ball is about half its bounding cube, and neighbour
  // queries are balls. `clip(block, lo, hi, r)` may also shrink the ball's radius r for that block.
  template <class Clip, class Run>
  bool for_each_run_in_ball(const Eigen::Vector3f& center, float radius, Clip&& clip, Run&& run) const {
    const Ball ball{center, radius};
    return walk_runs<true>(*this, ball_voxel_min(ball), ball_voxel_max(ball), &ball, clip, run);
  }
  template <class Clip, class Run>
  bool for_each_run_in_ball(const Eigen::Vector3f& center, float radius, Clip&& clip, Run&& run) {
    const Ball ball{center, radius};
    return walk_runs<true>(*this, ball_voxel_min(ball), ball_voxel_max(ball), &ball, clip, run);
  }

  // Appends a new point to its block's tail (creates the cell and block when needed). `point.voxel` is set here.
  // Returns the block (stable until commit() frees it, which it never does for a block holding a point).
  // Throws wiln::Error for a non-finite point or one beyond ±kMaxCoordinate.
  Block& append(MapPoint point);
  // Marks a block as changed (new points, removed flags, or values such as probabilities changed in place):
  // bumps its cell's version; commit() re-sorts it.
  void mark_modified(Block& block);
  // Re-sorts every changed block: tails enter the index, kRemoved points are dropped, empty blocks freed.
  // Returns how many points were removed.
  std::int64_t commit();
  bool has_uncommitted() const { return !modified_.empty(); }

  // Conversions. A cell cloud holds points and the descriptors normals, normal_valid, probability_dynamic,
  // observation_direction and normal_knn_radius (all float, bit-exact round trip).
  static PointCloud to_cloud(const Cell& cell);
  static Eigen::AlignedBox3d cell_box(const GridGeometry& g, const CellKey& key);
  // Builds a cell from a stored cloud. Missing descriptors take defaults (`prior` probability; normals to be
  // recomputed: kDirty; neighbourhood radius `unknown_knn_radius`); a point outside the cell, or non-finite, is
  // a wiln::Error naming the cell.
  static std::unique_ptr<Cell> cell_from_cloud(const GridGeometry& geometry, const CellKey& key,
                                               const PointCloud& cloud, float prior, float unknown_knn_radius);
  PointCloud to_cloud() const;  // every cell, in key order
  // The ICP reference: positions and normals (zero normal where degenerate, so that registration::Reference
  // flags it) of every block whose box comes within `radius` of `center` (radius 0: everything).
  PointCloud reference_cloud(const Eigen::Vector3d& center, double radius) const;

  // Order-independent checksum of positions (tests: nothing lost or duplicated across unload/load).
  static std::uint64_t checksum(const PointCloud& cloud);

 private:
  struct CellSlot {
    CellKey key;
    Cell* cell = nullptr;
    bool valid = false;
  };
  // The lookup cache is per thread (queries run in parallel during the normal and dynamic-filter passes) and
  // tagged with the map and its generation (bumped when cells leave).
  struct CellCache {
    const LocalMap* owner = nullptr;
    std::uint64_t generation = 0;
    std::array<CellSlot, 16> slots{};
  };
  Cell* lookup_cell(const CellKey& key) const;  // with a small direct-mapped cache
  struct Ball {
    Eigen::Vector3f center;
    float radius;
  };
  // The ball's voxel bounds, widened past float rounding of c ± r (a few ulps of |c| and r).
  static float ball_margin(const Ball& b) {
    return b.radius * 1e-5f + b.center.cwiseAbs().maxCoeff() * 5e-7f + 1e-6f;
  }
  Eigen::Vector3i ball_voxel_min(const Ball& b) const {
    return voxel_of(b.center - Eigen::Vector3f::Constant(b.radius + ball_margin(b)));
  }
  Eigen::Vector3i ball_voxel_max(const Ball& b) const {
    return voxel_of(b.center + Eigen::Vector3f::Constant(b.radius + ball_margin(b)));
  }
  template <bool InBall, class Self, class Clip, class Run>
  static bool walk_runs(Self& self, const Eigen::Vector3i& vmin, const Eigen::Vector3i& vmax, const Ball* ball,
                        Clip& clip, Run& run);
  Block& block_for(Cell& cell, const Eigen::Vector3i& block_index);
  void invalidate_cache() const;

  GridGeometry g_;
  std::unordered_map<CellKey, std::unique_ptr<Cell>, CellKeyHash> cells_;
  std::uint64_t generation_ = 0;
  std::uint64_t id_ = 0;  // unique per LocalMap instance (a new map at a freed address is not confused)
  std::int64_t points_ = 0;
  std::vector<Block*> modified_;
};

// ---- implementation of the template ---------------------------------------------------------------------

inline int floor_div(int a, int b) {
  const int q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

template <bool InBall, class Self, class Clip, class Run>
bool LocalMap::walk_runs(Self& self, const Eigen::Vector3i& vmin, const Eigen::Vector3i& vmax, const Ball* ball,
                         Clip& clip, Run& run) {
  const int n = self.g_.voxels_per_block;
  const Eigen::Vector3i bmin(floor_div(vmin.x(), n), floor_div(vmin.y(), n), floor_div(vmin.z(), n));
  const Eigen::Vector3i bmax(floor_div(vmax.x(), n), floor_div(vmax.y(), n), floor_div(vmax.z(), n));
  const double s = self.g_.voxel_size, inv = 1.0 / s;
  for (int bx = bmin.x(); bx <= bmax.x(); ++bx)
    for (int by = bmin.y(); by <= bmax.y(); ++by)
      for (int bz = bmin.z(); bz <= bmax.z(); ++bz) {
        auto* b = self.find_block(Eigen::Vector3i(bx, by, bz));
        if (!b || b->points.empty()) continue;
        const Eigen::Vector3i base = b->index * n;
        Eigen::Vector3i lo = (vmin - base).cwiseMax(b->vlo), hi = (vmax - base).cwiseMin(b->vhi);
        // Ball: squared radius in double with a small outward margin, so that the cut keeps every voxel holding
        // a point within the radius (voxel_of floors in double too).
        double r2 = 0;
        if constexpr (InBall) {
          float radius = ball->radius;
          if (!clip(*b, lo, hi, radius)) continue;
          const double r = static_cast<double>(radius) * (1.0 + 1e-6) + 1e-6;
          r2 = r * r;
        } else {
          (void)ball;
          if (!clip(*b, lo, hi)) continue;
        }
        if (b->indexed == 0 || (lo.array() > hi.array()).any()) continue;
        for (int x = lo.x(); x <= hi.x(); ++x) {
          double gx2 = 0;
          if constexpr (InBall) {
            const double x0 = static_cast<double>(base.x() + x) * s;
            const double gx = std::max({0.0, x0 - ball->center.x(), ball->center.x() - (x0 + s)});
            gx2 = gx * gx;
            if (gx2 > r2) continue;
          }
          // One column (x, y): false ends the walk.
          auto column = [&](int y) {
            int z0 = lo.z(), z1 = hi.z();
            if constexpr (InBall) {
              // The column meets the ball over |z − c_z| ≤ √(r² − g²), g its horizontal distance to c.
              const double y0 = static_cast<double>(base.y() + y) * s;
              const double gy = std::max({0.0, y0 - ball->center.y(), ball->center.y() - (y0 + s)});
              const double g2 = gx2 + gy * gy;
              if (g2 > r2) return true;
              const double hz = std::sqrt(r2 - g2), cz = ball->center.z();
              z0 = std::max(z0, static_cast<int>(std::floor((cz - hz) * inv)) - base.z());
              z1 = std::min(z1, static_cast<int>(std::floor((cz + hz) * inv)) - base.z());
              if (z0 > z1) return true;
            }
            const int v0 = (x * n + y) * n;
            const auto [first, last] = b->run_range(v0 + z0, v0 + z1);
            return !(first < last) || run(*b, first, last);
          };
          if (detail::legacy_paths) {
            for (int y = lo.y(); y <= hi.y(); ++y)
              if (!column(y)) return false;
          } else if (!b->for_each_column(x, lo.y(), hi.y(), n, column)) {
            return false;
          }
        }
      }
  return true;
}

template <class F>
void LocalMap::for_each_in_box(const Eigen::Vector3f& lo_p, const Eigen::Vector3f& hi_p, F&& f) const {
  for_each_run(
      voxel_of(lo_p), voxel_of(hi_p), [](const Block&, const Eigen::Vector3i&, const Eigen::Vector3i&) { return true; },
      [&](const Block& b, std::uint32_t first, std::uint32_t last) {
        for (std::uint32_t i = first; i < last; ++i) f(b.points[i]);
        return true;
      });
}

}  // namespace wiln::mapping

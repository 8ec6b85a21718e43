#include "wiln/mapping/local_map.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <sstream>

#include "wiln/core/error.hpp"

namespace wiln::mapping {

namespace {

constexpr std::string_view kKnnRadius = "normal_knn_radius";
constexpr std::uint32_t kMaxTail = 64;  // a longer tail is indexed at once (keeps ρ checks sub-linear)

std::string key_text(const CellKey& k) {
  std::ostringstream os;
  os << "(" << k.i << ", " << k.j << ", " << k.k << ")";
  return os.str();
}

std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace

GridGeometry GridGeometry::make(double cell_size, double rho) {
  if (!(cell_size > 0) || !std::isfinite(cell_size)) throw ConfigError("mapping: cell_size must be positive");
  if (!(rho > 0) || !std::isfinite(rho)) throw ConfigError("mapping: min_distance_new_point must be positive");
  GridGeometry g;
  g.cell_size = cell_size;
  g.blocks_per_cell = std::max(1, static_cast<int>(std::lround(cell_size / 2.0)));
  g.block_size = cell_size / g.blocks_per_cell;
  const double min_voxel = std::max(2.0 * rho, 0.2);
  g.voxels_per_block = std::clamp(static_cast<int>(std::floor(g.block_size / min_voxel + 1e-9)), 1, 20);
  g.voxel_size = g.block_size / g.voxels_per_block;
  return g;
}

// ---- Block / Cell ----------------------------------------------------------------------------------------

void Block::rebuild(int n) {
  // The indexed prefix is sorted by voxel and stays sorted when points are erased from it: count how many of
  // it survive, sort the tail and merge, stably (deterministic order).
  std::size_t prefix = std::min<std::size_t>(indexed, points.size());
  for (std::size_t i = 0; i < std::min<std::size_t>(indexed, points.size()); ++i)
    if (points[i].flags & MapPoint::kRemoved) --prefix;
  std::erase_if(points, [](const MapPoint& p) { return (p.flags & MapPoint::kRemoved) != 0; });
  const auto by_voxel = [](const MapPoint& a, const MapPoint& b) { return a.voxel < b.voxel; };
  const auto mid = points.begin() + static_cast<std::ptrdiff_t>(prefix);
  std::stable_sort(mid, points.end(), by_voxel);
  std::inplace_merge(points.begin(), mid, points.end(), by_voxel);
  indexed = static_cast<std::uint32_t>(points.size());

  const int voxels = n * n * n;
  const std::size_t words = static_cast<std::size_t>((voxels + 63) / 64);
  occupancy.assign(words, 0);
  columns.assign(static_cast<std::size_t>((n * n + 63) / 64), 0);
  word_rank.assign(words, 0);
  voxel_start.clear();
  box.setEmpty();
  max_knn_radius = 0.0f;
  normals_waiting = 0;
  vlo.setConstant(n);
  vhi.setConstant(-1);
  int last = -1;
  for (std::uint32_t i = 0; i < points.size(); ++i) {
    const MapPoint& p = points[i];
    if (p.voxel != last) {
      last = p.voxel;
      occupancy[static_cast<std::size_t>(last >> 6)] |= std::uint64_t{1} << (last & 63);
      columns[static_cast<std::size_t>((last / n) >> 6)] |= std::uint64_t{1} << ((last / n) & 63);
      voxel_start.push_back(i);
      const Eigen::Vector3i l(last / (n * n), (last / n) % n, last % n);
      vlo = vlo.cwiseMin(l);
      vhi = vhi.cwiseMax(l);
    }
    box.extend(p.position);
    max_knn_radius = std::max(max_knn_radius, p.knn_radius);
    normals_waiting += (p.flags & MapPoint::kDirty) != 0;
  }
  voxel_start.push_back(static_cast<std::uint32_t>(points.size()));
  std::uint32_t rank = 0;
  for (std::size_t w = 0; w < words; ++w) {
    word_rank[w] = rank;
    rank += popcount64(occupancy[w]);
  }
}

std::int64_t Cell::points() const {
  std::int64_t n = 0;
  for (const std::uint32_t b : occupied) n += static_cast<std::int64_t>(blocks[b]->points.size());
  return n;
}

Eigen::AlignedBox3f Cell::box() const {
  Eigen::AlignedBox3f b;
  b.setEmpty();
  for (const std::uint32_t i : occupied)
    if (!blocks[i]->box.isEmpty()) b.extend(blocks[i]->box);
  return b;
}

// ---- LocalMap ----------------------------------------------------------------------------------------------

LocalMap::LocalMap(const GridGeometry& geometry) : g_(geometry) {
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id++;
}

std::vector<CellKey> LocalMap::cell_keys() const {
  std::vector<CellKey> keys;
  keys.reserve(cells_.size());
  for (const auto& kv : cells_) keys.push_back(kv.first);
  std::sort(keys.begin(), keys.end());
  return keys;
}

void LocalMap::invalidate_cache() const { ++const_cast<LocalMap*>(this)->generation_; }

Cell* LocalMap::lookup_cell(const CellKey& key) const {
  thread_local CellCache cache;
  // id_ and generation_ together identify this map's current cell set.
  const std::uint64_t tag = id_ * 0x100000000ULL + generation_;
  if (cache.owner != this || cache.generation != tag) {
    cache.owner = this;
    cache.generation = tag;
    for (auto& s : cache.slots) s.valid = false;
  }
  CellSlot& slot = cache.slots[CellKeyHash{}(key) & (cache.slots.size() - 1)];
  if (slot.valid && slot.key == key) return slot.cell;
  const auto it = cells_.find(key);
  if (it == cells_.end()) return nullptr;
  slot = CellSlot{key, it->second.get(), true};
  return slot.cell;
}

const Cell* LocalMap::find_cell(const CellKey& key) const { return lookup_cell(key); }
Cell* LocalMap::find_cell(const CellKey& key) { return lookup_cell(key); }

void LocalMap::attach(std::unique_ptr<Cell> cell) {
  if (!cell) throw Error("LocalMap::attach: null cell");
  const CellKey key = cell->key;
  if (cells_.count(key)) throw Error("LocalMap::attach: cell " + key_text(key) + " is already loaded");
  const int m = g_.blocks_per_cell;
  if (static_cast<int>(cell->blocks.size()) != m * m * m)
    throw Error("LocalMap::attach: cell " + key_text(key) + " was built for another grid geometry");
  points_ += cell->points();
  cells_.emplace(key, std::move(cell));
}

std::unique_ptr<Cell> LocalMap::detach(const CellKey& key) {
  const auto it = cells_.find(key);
  if (it == cells_.end()) return nullptr;
  std::unique_ptr<Cell> c = std::move(it->second);
  cells_.erase(it);
  invalidate_cache();
  // A detached cell must not stay in the modified list.
  std::erase_if(modified_, [&](Block* b) {
    for (const std::uint32_t i : c->occupied)
      if (c->blocks[i].get() == b) return true;
    return false;
  });
  points_ -= c->points();
  return c;
}

void LocalMap::clear() {
  cells_.clear();
  modified_.clear();
  invalidate_cache();
  points_ = 0;
}

Eigen::Vector3i GridGeometry::voxel_of(const Eigen::Vector3f& p) const {
  const double inv = 1.0 / voxel_size;
  return Eigen::Vector3i(static_cast<int>(std::floor(static_cast<double>(p.x()) * inv)),
                         static_cast<int>(std::floor(static_cast<double>(p.y()) * inv)),
                         static_cast<int>(std::floor(static_cast<double>(p.z()) * inv)));
}

CellKey GridGeometry::cell_of_voxel(const Eigen::Vector3i& v) const {
  const int n = voxels_per_cell();
  return CellKey{floor_div(v.x(), n), floor_div(v.y(), n), floor_div(v.z(), n)};
}

Eigen::AlignedBox3d LocalMap::cell_box(const CellKey& k) const { return cell_box(g_, k); }

Eigen::AlignedBox3d LocalMap::cell_box(const GridGeometry& g, const CellKey& k) {
  const double s = g.cell_size;
  const Eigen::Vector3d lo(k.i * s, k.j * s, k.k * s);
  return Eigen::AlignedBox3d(lo, lo + Eigen::Vector3d::Constant(s));
}

Block* LocalMap::find_block(const Eigen::Vector3i& b) {
  return const_cast<Block*>(static_cast<const LocalMap*>(this)->find_block(b));
}

const Block* LocalMap::find_block(const Eigen::Vector3i& b) const {
  const int m = g_.blocks_per_cell;
  const CellKey key{floor_div(b.x(), m), floor_div(b.y(), m), floor_div(b.z(), m)};
  const Cell* c = lookup_cell(key);
  if (!c) return nullptr;
  const int lx = b.x() - key.i * m, ly = b.y() - key.j * m, lz = b.z() - key.k * m;
  return c->blocks[static_cast<std::size_t>((lx * m + ly) * m + lz)].get();
}

Block& LocalMap::block_for(Cell& cell, const Eigen::Vector3i& b) {
  const int m = g_.blocks_per_cell;
  const int lx = b.x() - cell.key.i * m, ly = b.y() - cell.key.j * m, lz = b.z() - cell.key.k * m;
  const auto idx = static_cast<std::uint32_t>((lx * m + ly) * m + lz);
  auto& slot = cell.blocks[idx];
  if (!slot) {
    slot = std::make_unique<Block>();
    slot->index = b;
    slot->cell = &cell;
    slot->rebuild(g_.voxels_per_block);  // empty index of the right size
    cell.occupied.push_back(idx);
  }
  return *slot;
}

bool LocalMap::any_within(const Eigen::Vector3f& p, float radius) const {
  const float r2 = radius * radius;
  const int n = g_.voxels_per_block;
  if (!detail::legacy_paths) {
    // Most scan points are rejected (≈ 95 % per forest sweep), and the close map point is most often in p's own
    // voxel: look there first (the full search below visits it again only when this finds nothing).
    const Eigen::Vector3i v = voxel_of(p);
    const Eigen::Vector3i bi(floor_div(v.x(), n), floor_div(v.y(), n), floor_div(v.z(), n));
    if (const Block* b = find_block(bi); b && b->indexed > 0) {
      const Eigen::Vector3i l = v - bi * n;
      const auto [first, last] = b->voxel_range((l.x() * n + l.y()) * n + l.z());
      for (std::uint32_t i = first; i < last; ++i)
        if ((b->points[i].position - p).squaredNorm() < r2 && !(b->points[i].flags & MapPoint::kRemoved)) return true;
    }
  }
  auto close = [&](const MapPoint& q) { return (q.position - p).squaredNorm() < r2 && !(q.flags & MapPoint::kRemoved); };
  bool found = false;
  for_each_run(
      voxel_of(p - Eigen::Vector3f::Constant(radius)), voxel_of(p + Eigen::Vector3f::Constant(radius)),
      [&](const Block& b, const Eigen::Vector3i&, const Eigen::Vector3i&) {
        // This update's new points (the tail) are not indexed yet: look at them all.
        for (std::size_t i = b.indexed; i < b.points.size() && !found; ++i) found = close(b.points[i]);
        return !found;
      },
      [&](const Block& b, std::uint32_t first, std::uint32_t last) {
        for (std::uint32_t i = first; i < last && !found; ++i) found = close(b.points[i]);
        return !found;
      });
  return found;
}

void LocalMap::knn(const Eigen::Vector3f& p, int k, float max_distance, float start_radius, Neighbours& out) const {
  out.sq_distance.resize(static_cast<std::size_t>(k));
  out.point.resize(static_cast<std::size_t>(k));
  const float max2 = max_distance * max_distance;
  float R = std::clamp(start_radius, static_cast<float>(g_.voxel_size) * 0.5f, max_distance);
  for (;;) {
    out.count = 0;
    const float R2 = R * R * 1.0001f;
    for_each_run_in_ball(
        p, R,
        // Only points within R count for exactness; a block whose points all lie farther is skipped.
        [&](const Block& b, const Eigen::Vector3i&, const Eigen::Vector3i&, float&) {
          return b.box.squaredExteriorDistance(p) <= R2;
        },
        [&](const Block& b, std::uint32_t first, std::uint32_t last) {
          for (std::uint32_t i = first; i < last; ++i) {
            const MapPoint& q = b.points[i];
            const float d2 = (q.position - p).squaredNorm();
            if (d2 > max2) continue;  // (after commit() no indexed point is kRemoved)
            if (out.count == k && d2 >= out.sq_distance[static_cast<std::size_t>(k - 1)]) continue;
            out.insert(d2, &q, k);
          }
          return true;
        });
    // Exact when the k-th distance is within the searched ball, or when the ball covers max_distance;
    // otherwise the k-th distance found bounds the true one: one more pass at that radius.
    if (out.count == k && out.sq_distance[static_cast<std::size_t>(k - 1)] <= R * R) return;
    if (R >= max_distance) return;
    // (The small factor keeps sqrt(d)² ≥ d despite rounding, so that the next pass is final.)
    R = out.count == k
            ? std::min(max_distance, std::sqrt(out.sq_distance[static_cast<std::size_t>(k - 1)]) * 1.0001f + 1e-6f)
            : std::min(max_distance, 2.0f * R);
  }
}

Block& LocalMap::append(MapPoint point) {
  const Eigen::Vector3f& x = point.position;
  if (!x.allFinite()) throw Error("mapping: a non-finite point cannot enter the map");
  if (x.cwiseAbs().maxCoeff() > kMaxCoordinate) {
    std::ostringstream os;
    os << "mapping: point (" << x.transpose() << ") is beyond the supported extent ±" << kMaxCoordinate << " m";
    throw Error(os.str());
  }
  const Eigen::Vector3i v = voxel_of(x);
  const CellKey key = cell_of_voxel(v);
  Cell* c = lookup_cell(key);
  if (!c) {
    auto cell = std::make_unique<Cell>();
    cell->key = key;
    const int m = g_.blocks_per_cell;
    cell->blocks.resize(static_cast<std::size_t>(m * m * m));
    c = cell.get();
    cells_.emplace(key, std::move(cell));
  }
  const int n = g_.voxels_per_block;
  const Eigen::Vector3i b(floor_div(v.x(), n), floor_div(v.y(), n), floor_div(v.z(), n));
  Block& blk = block_for(*c, b);
  const Eigen::Vector3i l = v - b * n;
  point.voxel = static_cast<std::uint16_t>((l.x() * n + l.y()) * n + l.z());
  blk.points.push_back(point);
  ++points_;
  mark_modified(blk);
  if (blk.points.size() - blk.indexed > kMaxTail) {
    const std::size_t before = blk.points.size();
    blk.rebuild(n);
    points_ -= static_cast<std::int64_t>(before - blk.points.size());
  }
  return blk;
}

void LocalMap::mark_modified(Block& block) {
  ++block.cell->version;
  if (block.modified) return;
  block.modified = true;
  modified_.push_back(&block);
}

std::int64_t LocalMap::commit() {
  std::int64_t removed = 0;
  bool freed = false;
  for (Block* b : modified_) {
    const std::size_t before = b->points.size();
    b->rebuild(g_.voxels_per_block);
    b->modified = false;
    removed += static_cast<std::int64_t>(before - b->points.size());
    if (b->points.empty()) freed = true;
  }
  modified_.clear();
  points_ -= removed;
  if (freed) {
    for (auto& entry : cells_) {
      auto& cell = entry.second;  // not a structured binding: clang 14 cannot capture one in the lambda
      std::erase_if(cell->occupied, [&](std::uint32_t i) {
        if (cell->blocks[i] && cell->blocks[i]->points.empty()) {
          cell->blocks[i].reset();
          return true;
        }
        return false;
      });
    }
  }
  return removed;
}

// ---- conversions -------------------------------------------------------------------------------------------

PointCloud LocalMap::to_cloud(const Cell& cell) {
  const auto n = static_cast<Eigen::Index>(cell.points());
  PointCloud out(n);
  out.add_descriptor(descriptor::kNormals, 3, 0.0f, true);
  out.add_descriptor(descriptor::kNormalValid, 1, 0.0f);
  out.add_descriptor(descriptor::kProbabilityDynamic, 1, 0.0f);
  out.add_descriptor(descriptor::kObservationDirection, 3, 0.0f, true);
  out.add_descriptor(kKnnRadius, 1, 0.0f);
  auto& N = out.descriptor(descriptor::kNormals);
  auto& V = out.descriptor(descriptor::kNormalValid);
  auto& P = out.descriptor(descriptor::kProbabilityDynamic);
  auto& O = out.descriptor(descriptor::kObservationDirection);
  auto& K = out.descriptor(kKnnRadius);
  // Blocks in index order: the same cell gives the same cloud whatever its history in RAM.
  std::vector<std::uint32_t> order = cell.occupied;
  std::sort(order.begin(), order.end());
  Eigen::Index j = 0;
  for (const std::uint32_t bi : order)
    for (const MapPoint& p : cell.blocks[bi]->points) {
      out.points().col(j) = p.position;
      N.col(j) = p.normal;
      V(0, j) = p.normal_valid ? 1.0f : 0.0f;
      P(0, j) = p.probability_dynamic;
      O.col(j) = p.observation;
      // A normal still pending (recompute_delay) is stored as such: a negative radius, so that whoever loads the
      // cell recomputes it (a cell written by a checkpoint, or unloaded, before its normals were due).
      K(0, j) = (p.flags & (MapPoint::kNew | MapPoint::kDirty)) ? -1.0f : p.knn_radius;
      ++j;
    }
  return out;
}

std::unique_ptr<Cell> LocalMap::cell_from_cloud(const GridGeometry& g_, const CellKey& key, const PointCloud& cloud,
                                                float prior, float unknown_knn_radius) {
  auto cell = std::make_unique<Cell>();
  cell->key = key;
  const int m = g_.blocks_per_cell, n = g_.voxels_per_block;
  cell->blocks.resize(static_cast<std::size_t>(m * m * m));
  const auto desc = [&](std::string_view name, int dim) -> const Eigen::MatrixXf* {
    const Descriptor* d = cloud.find(name);
    return d && d->dim() == dim ? &d->data : nullptr;
  };
  const Eigen::MatrixXf* N = desc(descriptor::kNormals, 3);
  const Eigen::MatrixXf* V = desc(descriptor::kNormalValid, 1);
  const Eigen::MatrixXf* P = desc(descriptor::kProbabilityDynamic, 1);
  const Eigen::MatrixXf* O = desc(descriptor::kObservationDirection, 3);
  const Eigen::MatrixXf* K = desc(kKnnRadius, 1);
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    MapPoint mp;
    mp.position = cloud.point(i);
    if (!mp.position.allFinite() || mp.position.cwiseAbs().maxCoeff() > kMaxCoordinate)
      throw Error("mapping: stored cell " + key_text(key) + " holds a non-finite or out-of-range point (index " +
                  std::to_string(i) + ")");
    const Eigen::Vector3i v = g_.voxel_of(mp.position);
    if (!(g_.cell_of_voxel(v) == key)) {
      std::ostringstream os;
      os << "mapping: stored cell " << key_text(key) << " holds point " << i << " at (" << mp.position.transpose()
         << "), which belongs to cell " << key_text(g_.cell_of_voxel(v)) << " (cell size " << g_.cell_size << " m)";
      throw Error(os.str());
    }
    bool normal_ok = false;
    if (N) {
      const Eigen::Vector3f nn = N->col(i);
      const float len = nn.norm();
      if (std::isfinite(len) && len > 1e-6f) {
        // Stored normals are unit already: rescaling them would change their last bits (round trips are exact).
        mp.normal = std::abs(len - 1.0f) > 1e-5f ? Eigen::Vector3f(nn / len) : nn;
        normal_ok = true;
      }
    }
    mp.normal_valid = normal_ok && (!V || (*V)(0, i) > 0.5f) ? 1 : 0;
    if (!N) mp.flags |= MapPoint::kDirty;  // no normals stored: recompute
    const float pd = P ? (*P)(0, i) : prior;
    mp.probability_dynamic = std::isfinite(pd) ? std::clamp(pd, 0.0f, 1.0f) : prior;
    bool obs_ok = false;
    if (O) {
      const Eigen::Vector3f o = O->col(i);
      const float len = o.norm();
      if (std::isfinite(len) && len > 1e-6f) {
        mp.observation = std::abs(len - 1.0f) > 1e-5f ? Eigen::Vector3f(o / len) : o;
        obs_ok = true;
      }
    }
    if (!obs_ok) mp.observation = normal_ok ? mp.normal : Eigen::Vector3f::UnitZ();
    if (!normal_ok) mp.normal = mp.observation;
    const float kr = K ? (*K)(0, i) : -1.0f;
    // Unknown neighbourhood radius: the largest possible, so that any change nearby recomputes the normal.
    mp.knn_radius = std::isfinite(kr) && kr >= 0 ? std::min(kr, unknown_knn_radius) : unknown_knn_radius;
    if (K && !(kr >= 0)) mp.flags |= MapPoint::kDirty;  // stored while its normal was pending (or unreadable)
    const Eigen::Vector3i b(floor_div(v.x(), n), floor_div(v.y(), n), floor_div(v.z(), n));
    const int lx = b.x() - key.i * m, ly = b.y() - key.j * m, lz = b.z() - key.k * m;
    const auto idx = static_cast<std::uint32_t>((lx * m + ly) * m + lz);
    auto& slot = cell->blocks[idx];
    if (!slot) {
      slot = std::make_unique<Block>();
      slot->index = b;
      slot->cell = cell.get();
      cell->occupied.push_back(idx);
    }
    const Eigen::Vector3i l = v - b * n;
    mp.voxel = static_cast<std::uint16_t>((l.x() * n + l.y()) * n + l.z());
    slot->points.push_back(mp);
  }
  for (const std::uint32_t idx : cell->occupied) {
    Block& b = *cell->blocks[idx];
    b.indexed = 0;
    b.rebuild(n);
    for (const MapPoint& p : b.points)
      if (p.flags & MapPoint::kDirty) b.normals_due = 0;  // at the next update
  }
  return cell;
}

PointCloud LocalMap::to_cloud() const {
  PointCloud out;
  for (const CellKey& k : cell_keys()) {
    PointCloud c = to_cloud(*cells_.at(k));
    if (out.empty() && out.descriptors().empty())
      out = std::move(c);
    else
      out.append(c);
  }
  return out;
}

PointCloud LocalMap::reference_cloud(const Eigen::Vector3d& center, double radius) const {
  std::vector<const Block*> chosen;
  Eigen::Index count = 0;
  const Eigen::Vector3f cf = center.cast<float>();
  const bool all = !(radius > 0);
  for (const auto& [key, cell] : cells_) {
    if (!all && cell_box(key).exteriorDistance(center) > radius) continue;
    for (const std::uint32_t bi : cell->occupied) {
      const Block* b = cell->blocks[bi].get();
      if (b->points.empty()) continue;
      if (!all && b->box.exteriorDistance(cf) > static_cast<float>(radius)) continue;
      chosen.push_back(b);
      count += static_cast<Eigen::Index>(b->points.size());
    }
  }
  // Deterministic order (the kd-tree and hence ICP results do not depend on hash-map iteration order).
  std::sort(chosen.begin(), chosen.end(), [](const Block* a, const Block* b) {
    return std::lexicographical_compare(a->index.data(), a->index.data() + 3, b->index.data(), b->index.data() + 3);
  });
  PointCloud out(count);
  auto& N = out.add_descriptor(descriptor::kNormals, 3, 0.0f, true);
  Eigen::Index j = 0;
  for (const Block* b : chosen)
    for (const MapPoint& p : b->points) {
      out.points().col(j) = p.position;
      if (p.normal_valid) N.col(j) = p.normal;  // else stays 0: Reference marks it degenerate
      ++j;
    }
  return out;
}

std::uint64_t LocalMap::checksum(const PointCloud& cloud) {
  std::uint64_t sum = 0;
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    std::uint32_t b[3];
    std::memcpy(b, cloud.point(i).data(), sizeof b);
    sum += mix64((static_cast<std::uint64_t>(b[0]) << 32 | b[1]) ^ mix64(b[2] + 0x9E3779B97F4A7C15ULL));
  }
  return sum;
}

}  // namespace wiln::mapping

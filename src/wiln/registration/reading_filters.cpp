#include "wiln/registration/reading_filters.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <unordered_map>

#include "wiln/core/error.hpp"

namespace wiln::registration {

namespace {
// SplitMix64: a tiny, fully specified generator, so that sampling is identical across standard libraries.
std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
}  // namespace

bool ReadingFilter::mark(const Eigen::Matrix3Xf&, std::vector<std::uint8_t>&, Eigen::Index) const { return false; }

RandomSamplingFilter::RandomSamplingFilter(double ratio, std::uint64_t seed) : ratio_(ratio), seed_(seed) {
  if (!(ratio > 0.0 && ratio <= 1.0)) throw ConfigError("random_sampling: ratio must be in (0, 1]");
}

void RandomSamplingFilter::apply(PointCloud& cloud) const {
  if (ratio_ >= 1.0 || cloud.empty()) return;
  std::uint64_t s = seed_ ^ (static_cast<std::uint64_t>(cloud.size()) * 0x2545F4914F6CDD1DULL);
  const auto threshold = static_cast<std::uint64_t>(ratio_ * 18446744073709551615.0);
  std::vector<std::uint8_t> keep(static_cast<size_t>(cloud.size()));
  for (auto& k : keep) k = splitmix(s) <= threshold;
  cloud.keep_if(keep);
}

bool RandomSamplingFilter::mark(const Eigen::Matrix3Xf&, std::vector<std::uint8_t>& keep, Eigen::Index kept) const {
  if (ratio_ >= 1.0 || kept == 0) return true;
  // The generator apply() would seed for a cloud of `kept` points, one draw per kept point in order.
  std::uint64_t s = seed_ ^ (static_cast<std::uint64_t>(kept) * 0x2545F4914F6CDD1DULL);
  const auto threshold = static_cast<std::uint64_t>(ratio_ * 18446744073709551615.0);
  for (auto& k : keep)
    if (k) k = splitmix(s) <= threshold;
  return true;
}

BoundingBoxFilter::BoundingBoxFilter(const std::array<double, 6>& box, bool remove_inside)
    : box_(box), remove_inside_(remove_inside) {
  if (box[0] > box[1] || box[2] > box[3] || box[4] > box[5])
    throw ConfigError("bounding_box: each min must be ≤ its max (order x_min, x_max, y_min, y_max, z_min, z_max)");
}

void BoundingBoxFilter::apply(PointCloud& cloud) const {
  const auto& P = cloud.points();
  std::vector<std::uint8_t> keep(static_cast<size_t>(cloud.size()));
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    const bool inside = P(0, i) >= box_[0] && P(0, i) <= box_[1] && P(1, i) >= box_[2] && P(1, i) <= box_[3] &&
                        P(2, i) >= box_[4] && P(2, i) <= box_[5];
    keep[static_cast<size_t>(i)] = inside != remove_inside_;
  }
  cloud.keep_if(keep);
}

bool BoundingBoxFilter::mark(const Eigen::Matrix3Xf& P, std::vector<std::uint8_t>& keep, Eigen::Index) const {
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    auto& k = keep[static_cast<size_t>(i)];
    if (!k) continue;
    const bool inside = P(0, i) >= box_[0] && P(0, i) <= box_[1] && P(1, i) >= box_[2] && P(1, i) <= box_[3] &&
                        P(2, i) >= box_[4] && P(2, i) <= box_[5];
    k = inside != remove_inside_;
  }
  return true;
}

RadiusFilter::RadiusFilter(double max_radius, double min_radius) : max_(max_radius), min_(min_radius) {
  if (!(max_radius > 0) || min_radius < 0 || min_radius >= max_radius)
    throw ConfigError("radius: need 0 ≤ min_radius < max_radius");
}

void RadiusFilter::apply(PointCloud& cloud) const {
  const auto& P = cloud.points();
  const double max2 = max_ * max_, min2 = min_ * min_;
  std::vector<std::uint8_t> keep(static_cast<size_t>(cloud.size()));
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    const double r2 = P.col(i).cast<double>().squaredNorm();
    keep[static_cast<size_t>(i)] = r2 <= max2 && r2 >= min2;
  }
  cloud.keep_if(keep);
}

bool RadiusFilter::mark(const Eigen::Matrix3Xf& P, std::vector<std::uint8_t>& keep, Eigen::Index) const {
  const double max2 = max_ * max_, min2 = min_ * min_;
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    auto& k = keep[static_cast<size_t>(i)];
    if (!k) continue;
    const double r2 = P.col(i).cast<double>().squaredNorm();
    k = r2 <= max2 && r2 >= min2;
  }
  return true;
}

VoxelGridFilter::VoxelGridFilter(double size) : size_(size) {
  if (!(size > 0)) throw ConfigError("voxel_grid: size must be positive");
}

void VoxelGridFilter::apply(PointCloud& cloud) const {
  if (cloud.empty()) return;
  struct Cell {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    Eigen::Index best = -1;
    double best_d = std::numeric_limits<double>::max();
  };
  const auto& P = cloud.points();
  auto key_of = [&](Eigen::Index i) {
    const auto k = (P.col(i).cast<double>() / size_).array().floor().cast<std::int64_t>();
    // 21 bits per axis: ±10^6 voxels, far beyond any lidar range at cm resolution.
    return (static_cast<std::uint64_t>(k.x() & 0x1FFFFF) << 42) | (static_cast<std::uint64_t>(k.y() & 0x1FFFFF) << 21) |
           static_cast<std::uint64_t>(k.z() & 0x1FFFFF);
  };
  std::unordered_map<std::uint64_t, Cell> cells;
  cells.reserve(static_cast<size_t>(P.cols()));
  std::vector<std::uint64_t> keys(static_cast<size_t>(P.cols()));
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    keys[static_cast<size_t>(i)] = key_of(i);
    Cell& c = cells[keys[static_cast<size_t>(i)]];
    c.sum += P.col(i).cast<double>();
    ++c.n;
  }
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    Cell& c = cells[keys[static_cast<size_t>(i)]];
    const double d = (P.col(i).cast<double>() - c.sum / c.n).squaredNorm();
    if (d < c.best_d) {
      c.best_d = d;
      c.best = i;
    }
  }
  std::vector<std::uint8_t> keep(static_cast<size_t>(P.cols()), 0);
  for (const auto& [k, c] : cells) keep[static_cast<size_t>(c.best)] = 1;
  cloud.keep_if(keep);
}

ReadingFilterChain table1_reading_filters() {
  return {std::make_shared<BoundingBoxFilter>(std::array<double, 6>{-1.5, 0.5, -1.0, 1.0, -1.0, 0.5}),
          std::make_shared<BoundingBoxFilter>(std::array<double, 6>{-10.0, -1.5, -2.5, 2.5, -1.0, 1.0}),
          std::make_shared<RandomSamplingFilter>(0.7), std::make_shared<RadiusFilter>(80.0)};
}

ReadingFilterChain make_reading_filters(config::Section& section, const std::string& key,
                                        const ReadingFilterChain& fallback) {
  if (!section.has(key)) {
    section.raw(key);  // an explicit empty/null list is read too
    return fallback;
  }
  ReadingFilterChain chain;
  for (auto& item : section.list(key)) {
    // Each item is a one-key mapping: {filter_name: {parameters}}.
    int found = 0;
    if (item.has("random_sampling")) {
      ++found;
      auto s = item.child("random_sampling");
      chain.push_back(std::make_shared<RandomSamplingFilter>(s.number("ratio", 0.7, 1e-6, 1.0),
                                                             static_cast<std::uint64_t>(s.integer("seed", 0, 0, 1 << 30))));
      s.finish();
    }
    if (item.has("bounding_box")) {
      ++found;
      auto s = item.child("bounding_box");
      const double inf = std::numeric_limits<double>::infinity();
      std::array<double, 6> b{s.number("x_min", -inf, -inf, inf), s.number("x_max", inf, -inf, inf),
                              s.number("y_min", -inf, -inf, inf), s.number("y_max", inf, -inf, inf),
                              s.number("z_min", -inf, -inf, inf), s.number("z_max", inf, -inf, inf)};
      const bool remove_inside = s.flag("remove_inside", true);
      s.finish();
      try {
        chain.push_back(std::make_shared<BoundingBoxFilter>(b, remove_inside));
      } catch (const ConfigError& e) {
        throw ConfigError("config: '" + s.path() + "': " + e.what());
      }
    }
    if (item.has("radius")) {
      ++found;
      auto s = item.child("radius");
      const double mx = s.number("max_radius", 80.0, 1e-3, 1e6);
      const double mn = s.number("min_radius", 0.0, 0.0, 1e6);
      s.finish();
      if (mn >= mx) throw ConfigError("config: '" + s.path() + "': min_radius must be below max_radius");
      chain.push_back(std::make_shared<RadiusFilter>(mx, mn));
    }
    if (item.has("voxel_grid")) {
      ++found;
      auto s = item.child("voxel_grid");
      chain.push_back(std::make_shared<VoxelGridFilter>(s.number("size", 0.25, 1e-4, 1e3)));
      s.finish();
    }
    if (found != 1) {
      item.finish();  // names an unknown filter if there is one
      throw ConfigError("config: '" + item.path() +
                        "' must name exactly one filter: random_sampling, bounding_box, radius or voxel_grid");
    }
    item.finish();
  }
  return chain;
}

void apply_filters(const ReadingFilterChain& chain, PointCloud& cloud) {
  for (const auto& f : chain) f->apply(cloud);
}

PointCloud filtered_points(const ReadingFilterChain& chain, const PointCloud& reading) {
  // Works on positions only: every shipped filter looks at positions alone. A filter without a mask form
  // gets the compacted positions and filters them with apply(); the mask restarts from its output.
  PointCloud current;
  const Eigen::Matrix3Xf* P = &reading.points();
  std::vector<std::uint8_t> keep(static_cast<size_t>(P->cols()));
  Eigen::Index kept = 0;
  for (Eigen::Index i = 0; i < P->cols(); ++i) {
    const bool finite = P->col(i).allFinite();
    keep[static_cast<size_t>(i)] = finite;
    kept += finite;
  }
  auto compact = [&] {
    PointCloud c(kept);
    Eigen::Index j = 0;
    for (Eigen::Index i = 0; i < P->cols(); ++i)
      if (keep[static_cast<size_t>(i)]) c.point(j++) = P->col(i);
    return c;
  };
  for (const auto& f : chain) {
    if (f->mark(*P, keep, kept)) {
      kept = 0;
      for (auto k : keep) kept += k;
      continue;
    }
    current = compact();
    f->apply(current);
    P = &current.points();
    keep.assign(static_cast<size_t>(P->cols()), 1);
    kept = P->cols();
  }
  if (P == &current.points() && kept == P->cols()) return current;
  return compact();
}

}  // namespace wiln::registration

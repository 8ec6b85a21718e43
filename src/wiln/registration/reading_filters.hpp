#pragma once
// Reading (input) filters of the ICP chain, report §3.2 and Table 1, applied once per scan in the lidar frame
// before the prior: random subsampling (η_s), bounding boxes (b_1, b_2: remove the robot body), maximum
// radius (r). A voxel grid is offered too (not in Table 1; users of other registration libraries expect it).
// Filters form an ordered chain, configured as a YAML list as in libpointmatcher.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "wiln/core/config.hpp"
#include "wiln/core/point_cloud.hpp"

namespace wiln::registration {

class ReadingFilter {
 public:
  virtual ~ReadingFilter() = default;
  virtual std::string name() const = 0;
  // Filters in place. Deterministic: the same input gives the same output.
  virtual void apply(PointCloud& cloud) const = 0;
  // Mask form, for filtered_points(): among the points with keep[i] != 0 (`kept` of them), clears keep[i]
  // for those apply() would remove from the cloud of the kept points, in order. Returns false when the
  // filter has no mask form (apply() is used then).
  virtual bool mark(const Eigen::Matrix3Xf& points, std::vector<std::uint8_t>& keep, Eigen::Index kept) const;
};

// Keeps each point with probability `ratio` (η_s), drawn from a generator seeded by `seed` and the scan's
// size, so a run is reproducible.
class RandomSamplingFilter : public ReadingFilter {
 public:
  explicit RandomSamplingFilter(double ratio, std::uint64_t seed = 0);
  std::string name() const override { return "random_sampling"; }
  void apply(PointCloud& cloud) const override;
  bool mark(const Eigen::Matrix3Xf& points, std::vector<std::uint8_t>& keep, Eigen::Index kept) const override;
  double ratio() const { return ratio_; }

 private:
  double ratio_;
  std::uint64_t seed_;
};

// Axis-aligned box b = (x_min, x_max, y_min, y_max, z_min, z_max), Table 1's order. Removes the points
// inside (the robot body) by default, or keeps only them.
class BoundingBoxFilter : public ReadingFilter {
 public:
  BoundingBoxFilter(const std::array<double, 6>& box, bool remove_inside = true);
  std::string name() const override { return "bounding_box"; }
  void apply(PointCloud& cloud) const override;
  bool mark(const Eigen::Matrix3Xf& points, std::vector<std::uint8_t>& keep, Eigen::Index kept) const override;
  const std::array<double, 6>& box() const { return box_; }

 private:
  std::array<double, 6> box_;
  bool remove_inside_;
};

// Keeps points with min_radius ≤ ‖p‖ ≤ max_radius (r) around the sensor origin.
class RadiusFilter : public ReadingFilter {
 public:
  RadiusFilter(double max_radius, double min_radius = 0.0);
  std::string name() const override { return "radius"; }
  void apply(PointCloud& cloud) const override;
  bool mark(const Eigen::Matrix3Xf& points, std::vector<std::uint8_t>& keep, Eigen::Index kept) const override;
  double max_radius() const { return max_; }

 private:
  double max_;
  double min_;
};

// One point per occupied voxel of edge `size`: the point nearest the voxel centroid (a real measured point,
// descriptors kept).
class VoxelGridFilter : public ReadingFilter {
 public:
  explicit VoxelGridFilter(double size);
  std::string name() const override { return "voxel_grid"; }
  void apply(PointCloud& cloud) const override;

 private:
  double size_;
};

using ReadingFilterChain = std::vector<std::shared_ptr<const ReadingFilter>>;

// Builds a chain from a YAML list such as
//   - bounding_box: {x_min: -1.5, x_max: 0.5, ..., remove_inside: true}
//   - random_sampling: {ratio: 0.7}
// `section` is the parent section, `key` the list's key. Unknown filter names and keys are errors.
ReadingFilterChain make_reading_filters(config::Section& section, const std::string& key,
                                        const ReadingFilterChain& fallback);
// Table 1's chain: b_1, b_2, η_s = 0.7, r = 80 m.
ReadingFilterChain table1_reading_filters();

void apply_filters(const ReadingFilterChain& chain, PointCloud& cloud);
// The positions ICP needs from a raw reading: non-finite points dropped, then the chain — exactly the points
// (and order) of drop_invalid(false) + apply_filters(), without copying and compacting every descriptor after
// every filter (one mask, one gather; measured in BENCHMARKS.md). The result has no descriptors.
PointCloud filtered_points(const ReadingFilterChain& chain, const PointCloud& reading);

}  // namespace wiln::registration

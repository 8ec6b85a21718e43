#pragma once
// The global map (ALGORITHMS.md §5, report §3.3): the local map plus every stored cell not loaded. This file
// builds the stored part: the cells of one map merged into one cloud, optionally limited to an x/y region and
// without the cells already loaded in the local map.
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "wiln/core/point_cloud.hpp"
#include "wiln/store/map_database.hpp"

namespace wiln::store {

// Axis-aligned x/y rectangle in the map frame, bounds included. z is not limited.
struct Region {
  double x_min = 0, y_min = 0, x_max = 0, y_max = 0;
  bool contains(double x, double y) const { return x >= x_min && x <= x_max && y >= y_min && y <= y_max; }
};
// Parses "xmin,ymin,xmax,ymax" (four finite numbers, min < max); throws wiln::Error otherwise.
Region parse_region(const std::string& text);

struct GlobalMapOptions {
  std::optional<Region> region;  // keep only points inside
  std::set<CellKey> exclude;     // cells already in the local map
};

struct GlobalMapStats {
  std::int64_t cells_read = 0, cells_outside_region = 0, cells_excluded = 0;
  std::int64_t points = 0;
  // Descriptors present in some cells only (or with another dimension): left out of the merged cloud.
  std::vector<std::string> dropped_descriptors;
};

// Reads every cell of `map` (one snapshot, so a concurrent writer cannot mix states), skips cells whose stored
// bounding box misses the region, filters points by region, and concatenates in key order. Descriptors common
// to every read cell (same name, dimension and direction flag) are kept. Throws wiln::Error for an unknown map
// or a damaged cell.
PointCloud load_global_map(const MapDatabase& db, const std::string& map, const GlobalMapOptions& options = {},
                           GlobalMapStats* stats = nullptr);

}  // namespace wiln::store

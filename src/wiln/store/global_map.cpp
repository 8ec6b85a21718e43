#include "wiln/store/global_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "wiln/core/error.hpp"

namespace wiln::store {

Region parse_region(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    while (end && (*end == ' ' || *end == '\t')) ++end;
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(x))
      throw Error("region '" + text + "': '" + item + "' is not a finite number");
    v.push_back(x);
  }
  if (v.size() != 4 || (!text.empty() && text.back() == ','))
    throw Error("region '" + text + "': expected four numbers xmin,ymin,xmax,ymax");
  const Region r{v[0], v[1], v[2], v[3]};
  if (!(r.x_min < r.x_max && r.y_min < r.y_max))
    throw Error("region '" + text + "': needs xmin < xmax and ymin < ymax");
  return r;
}

PointCloud load_global_map(const MapDatabase& db, const std::string& map, const GlobalMapOptions& options,
                           GlobalMapStats* stats) {
  GlobalMapStats st;
  const MapDatabase::ReadSnapshot snapshot(db);
  std::vector<CellKey> keys;
  Eigen::Index capacity = 0;  // points of the cells to read: the output is allocated once
  for (const CellEntry& e : db.cell_entries(map)) {
    if (options.exclude.count(e.key)) {
      ++st.cells_excluded;
      continue;
    }
    if (options.region) {
      const Region& r = *options.region;
      if (e.box.max().x() < r.x_min || e.box.min().x() > r.x_max || e.box.max().y() < r.y_min ||
          e.box.min().y() > r.y_max) {
        ++st.cells_outside_region;
        continue;
      }
    }
    keys.push_back(e.key);
    capacity += e.points;
  }

  // Descriptors kept: those of the first cell that every later cell has with the same shape. One dropped
  // late is removed from the output (its earlier values discarded).
  PointCloud out;
  std::set<std::string> dropped;
  Eigen::Index at = 0;
  bool first = true;
  constexpr std::size_t kBatch = 8;  // cells decoded in parallel at a time: bounds the memory held besides `out`
  for (std::size_t b = 0; b < keys.size(); b += kBatch) {
    const std::vector<CellKey> batch(keys.begin() + static_cast<std::ptrdiff_t>(b),
                                     keys.begin() + static_cast<std::ptrdiff_t>(std::min(keys.size(), b + kBatch)));
    for (std::optional<PointCloud>& cell : db.read_cells(map, batch)) {
      if (!cell) continue;  // cannot happen inside the snapshot; harmless
      ++st.cells_read;
      if (options.region) {
        std::vector<std::uint8_t> keep(static_cast<std::size_t>(cell->size()));
        for (Eigen::Index n = 0; n < cell->size(); ++n)
          keep[static_cast<std::size_t>(n)] = options.region->contains(cell->point(n).x(), cell->point(n).y()) ? 1 : 0;
        cell->keep_if(keep);
      }
      if (first) {
        out = PointCloud(capacity);
        for (const Descriptor& d : cell->descriptors()) out.add_descriptor(d.name, d.dim(), 0.0f, d.is_direction);
        first = false;
      }
      std::vector<std::string> gone;
      for (const Descriptor& d : out.descriptors()) {
        const Descriptor* o = cell->find(d.name);
        if (!o || o->dim() != d.dim() || o->is_direction != d.is_direction) gone.push_back(d.name);
      }
      for (const auto& g : gone) {
        out.remove_descriptor(g);
        dropped.insert(g);
      }
      for (const Descriptor& d : cell->descriptors())
        if (!out.has(d.name)) dropped.insert(d.name);
      const Eigen::Index n = cell->size();
      out.points().middleCols(at, n) = cell->points();
      for (std::size_t k = 0; k < out.descriptors().size(); ++k) {
        const std::string& name = out.descriptors()[k].name;
        out.descriptor(name).middleCols(at, n) = cell->find(name)->data;
      }
      at += n;
    }
  }
  out.resize(at);
  st.points = at;
  st.dropped_descriptors.assign(dropped.begin(), dropped.end());
  if (stats) *stats = st;
  return out;
}

}  // namespace wiln::store

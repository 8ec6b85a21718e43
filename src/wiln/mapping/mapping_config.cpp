#include "wiln/mapping/mapping_config.hpp"

#include <cmath>
#include <memory>
#include <sstream>

#include "wiln/core/error.hpp"

namespace wiln::mapping {

const char* to_string(UpdateCondition c) {
  switch (c) {
    case UpdateCondition::EveryScan: return "every_scan";
    case UpdateCondition::Distance: return "distance";
    case UpdateCondition::Delay: return "delay";
    case UpdateCondition::Overlap: return "overlap";
  }
  return "unknown";
}

registration::ReadingFilterChain table1_body_filters() {
  using registration::BoundingBoxFilter;
  return {std::make_shared<BoundingBoxFilter>(std::array<double, 6>{-1.5, 0.5, -1.0, 1.0, -1.0, 0.5}, true),
          std::make_shared<BoundingBoxFilter>(std::array<double, 6>{-10.0, -1.5, -2.5, 2.5, -1.0, 1.0}, true)};
}

MappingConfig read_mapping_config(config::Section s) {
  MappingConfig c;
  c.min_distance_new_point = s.number("min_distance_new_point", 0.1, 1e-3, 100.0);
  c.cell_size = s.number("cell_size", 20.0, 1.0, 1e4);
  c.sensor_range = s.number("sensor_range", 80.0, 0.1, 1e4);
  c.buffer_cells = s.integer("buffer_cells", 2, 0, 100);
  c.rewindow_cells = s.integer("rewindow_cells", 2, 1, 100);
  c.background_update = s.flag("background_update", true);
  // A window bound lags the sensor by up to rewindow_cells − 1 cells: the buffer must cover that lag, or points
  // land in stored cells that are not loaded (ALGORITHMS.md §5 uses 2 and 2).
  if (c.buffer_cells < c.rewindow_cells - 1)
    throw ConfigError("config: '" + s.path() + ".buffer_cells' (" + std::to_string(c.buffer_cells) +
                      ") must be at least rewindow_cells − 1 (" + std::to_string(c.rewindow_cells - 1) + ")");

  {
    auto n = s.child("surface_normals");
    c.surface_normals.knn = n.integer("knn", 15, 3, 200);
    c.surface_normals.min_planarity_ratio = n.number("min_planarity_ratio", 1e-4, 0.0, 1.0);
    c.surface_normals.max_distance = n.number("max_distance", 1.0, 1e-3, 100.0);
    c.surface_normals.recompute_delay = n.integer("recompute_delay", 0, 0, 64);
    n.finish();
  }
  {
    auto d = s.child("dynamic_filter");
    auto& o = c.dynamic_filter;
    o.enabled = d.flag("enabled", true);
    o.threshold = d.number("tau_d", 0.8, 0.0, 1.0);
    o.prior = d.number("prior", 0.6, 0.0, 1.0);
    o.alpha = d.number("alpha", 0.8, 0.0, 1.0);
    o.beta = d.number("beta", 0.99, 0.0, 1.0);
    o.beam_half_angle = d.number("beam_half_angle", 0.01, 1e-5, 0.5);
    o.eps_a = d.number("eps_a", 0.01, 0.0, 1.0);
    o.eps_d = d.number("eps_d", 0.01, 0.0, 10.0);
    o.surface_aware = d.flag("surface_aware", true);
    d.finish();
  }
  {
    auto u = s.child("update_condition");
    const std::string type = u.text("type", "every_scan", {"every_scan", "distance", "delay", "overlap"});
    if (type == "every_scan") {
      c.update_condition = UpdateCondition::EveryScan;
      if (u.has("value") && u.number("value", 0.0, -1e300, 1e300) != 0.0)
        throw ConfigError("config: '" + u.path() + ".value' has no meaning with type every_scan (remove it)");
    } else if (type == "distance") {
      c.update_condition = UpdateCondition::Distance;
      c.update_value = u.number("value", 1.0, 0.0, 1e6);
    } else if (type == "delay") {
      c.update_condition = UpdateCondition::Delay;
      c.update_value = u.number("value", 0.5, 0.0, 1e6);
    } else {
      c.update_condition = UpdateCondition::Overlap;
      c.update_value = u.number("value", 0.9, 0.0, 1.0);
    }
    u.finish();
  }
  {
    auto r = s.child("reference");
    c.reference.radius = r.number("radius", 100.0, 0.0, 1e5);
    c.reference.rebuild_distance = r.number("rebuild_distance", 10.0, 0.0, 1e5);
    c.reference.rebuild_every = r.integer("rebuild_every", c.reference.rebuild_every, 1, 1000);
    c.reference.background = r.flag("background", true);
    r.finish();
  }
  c.input_filters_given = s.has("input_filters");
  c.input_filters = registration::make_reading_filters(s, "input_filters", table1_body_filters());
  s.finish();

  if (c.reference.radius > 0 && c.reference.radius < c.sensor_range) {
    std::ostringstream os;
    os << "config: '" << s.path() << ".reference.radius' (" << c.reference.radius
       << " m) must be 0 (whole local map) or at least sensor_range (" << c.sensor_range
       << " m): the reading reaches that far";
    throw ConfigError(os.str());
  }
  return c;
}

void resolve_shared_parameters(MappingConfig& m, const registration::IcpConfig& registration) {
  const auto& rn = registration.reference.normals;
  const auto& mn = m.surface_normals;
  if (rn.knn != mn.knn || rn.min_planarity_ratio != mn.min_planarity_ratio) {
    std::ostringstream os;
    os << "config: 'registration.reference.surface_normals' (knn " << rn.knn << ", min_planarity_ratio "
       << rn.min_planarity_ratio << ") differs from 'mapping.surface_normals' (knn " << mn.knn
       << ", min_planarity_ratio " << mn.min_planarity_ratio << "): both are the report's n_n; set them equal";
    throw ConfigError(os.str());
  }
  registration::ReadingFilterChain boxes;
  for (const auto& f : registration.reading_filters) {
    if (const auto* r = dynamic_cast<const registration::RadiusFilter*>(f.get())) {
      if (std::abs(r->max_radius() - m.sensor_range) > 1e-9) {
        std::ostringstream os;
        os << "config: 'mapping.sensor_range' (" << m.sensor_range
           << " m) differs from the registration radius filter's max_radius (" << r->max_radius()
           << " m): both are the report's r (§3.2, §3.3); set them equal";
        throw ConfigError(os.str());
      }
    }
    if (dynamic_cast<const registration::BoundingBoxFilter*>(f.get())) boxes.push_back(f);
  }
  if (!m.input_filters_given) m.input_filters = boxes;
}

}  // namespace wiln::mapping

// The `mapping` section: Table 1 defaults, strict keys, the shared r, and config/wiln.yaml.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/mapping/mapping_config.hpp"

using namespace wiln;
using namespace wiln::mapping;

namespace {
MappingConfig parse(const std::string& yaml) {
  return read_mapping_config(config::Section(config::load_string(yaml)["mapping"], "mapping"));
}
// The ConfigError's message, or "" when the document is accepted.
std::string config_error(const std::string& yaml) {
  try {
    parse(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
// resolve_shared_parameters' ConfigError message, or "" when it accepts the pair.
std::string resolve_error(MappingConfig& c, const registration::IcpConfig& registration) {
  try {
    resolve_shared_parameters(c, registration);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(MappingConfig, DefaultsAreTable1) {
  const MappingConfig c = read_mapping_config(config::Section(YAML::Node(), "mapping"));
  EXPECT_DOUBLE_EQ(c.min_distance_new_point, 0.1);  // ρ
  EXPECT_DOUBLE_EQ(c.cell_size, 20.0);              // v_s
  EXPECT_DOUBLE_EQ(c.sensor_range, 80.0);           // r
  EXPECT_EQ(c.surface_normals.knn, 15);             // n_n
  EXPECT_DOUBLE_EQ(c.dynamic_filter.threshold, 0.8);  // τ_d
  EXPECT_DOUBLE_EQ(c.dynamic_filter.prior, 0.6);
  EXPECT_DOUBLE_EQ(c.dynamic_filter.alpha, 0.8);
  EXPECT_DOUBLE_EQ(c.dynamic_filter.beta, 0.99);
  EXPECT_DOUBLE_EQ(c.dynamic_filter.beam_half_angle, 0.01);
  EXPECT_DOUBLE_EQ(c.dynamic_filter.eps_a, 0.01);
  EXPECT_DOUBLE_EQ(c.dynamic_filter.eps_d, 0.01);
  EXPECT_EQ(c.update_condition, UpdateCondition::EveryScan);
  EXPECT_EQ(c.buffer_cells, 2);
  EXPECT_EQ(c.rewindow_cells, 2);
  EXPECT_FALSE(c.input_filters_given);
  EXPECT_EQ(c.input_filters.size(), 2u);  // b_1, b_2
}

TEST(MappingConfig, PartFileHasEveryKeyWithTheDefaults) {
  const auto path = test::source_dir() / "config" / "wiln.yaml";
  const YAML::Node root = config::load_file(path.string());
  const MappingConfig c = read_mapping_config(config::Section(root["mapping"], "mapping"));
  const MappingConfig d = read_mapping_config(config::Section(YAML::Node(), "mapping"));
  EXPECT_EQ(c.min_distance_new_point, d.min_distance_new_point);
  EXPECT_EQ(c.cell_size, d.cell_size);
  EXPECT_EQ(c.sensor_range, d.sensor_range);
  EXPECT_EQ(c.surface_normals.knn, d.surface_normals.knn);
  EXPECT_EQ(c.surface_normals.max_distance, d.surface_normals.max_distance);
  EXPECT_EQ(c.dynamic_filter.threshold, d.dynamic_filter.threshold);
  EXPECT_EQ(c.dynamic_filter.beam_half_angle, d.dynamic_filter.beam_half_angle);
  EXPECT_EQ(c.update_condition, d.update_condition);
  EXPECT_EQ(c.reference.radius, d.reference.radius);
  EXPECT_EQ(c.reference.rebuild_distance, d.reference.rebuild_distance);
  EXPECT_EQ(c.reference.rebuild_every, d.reference.rebuild_every);
  // Every key the reader knows appears in the file (commented-out input_filters and value aside).
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  for (const char* key : {"min_distance_new_point", "cell_size", "sensor_range", "buffer_cells", "rewindow_cells",
                          "knn", "min_planarity_ratio", "max_distance", "enabled", "tau_d", "prior", "alpha", "beta",
                          "beam_half_angle", "eps_a", "eps_d", "type", "value", "radius", "rebuild_distance", "rebuild_every",
                          "background", "input_filters"})
    EXPECT_NE(text.str().find(std::string(key) + ":"), std::string::npos) << key;
}

TEST(MappingConfig, UnknownKeyIsAnErrorNamingIt) {
  EXPECT_NE(config_error("mapping: {min_distance_new_pont: 0.2}").find("min_distance_new_pont"), std::string::npos);
  EXPECT_THROW(parse("mapping: {dynamic_filter: {tau: 0.5}}"), ConfigError);
  EXPECT_THROW(parse("mapping: {min_distance_new_point: -1}"), ConfigError);
  EXPECT_THROW(parse("mapping: {dynamic_filter: {tau_d: 1.5}}"), ConfigError);
  EXPECT_THROW(parse("mapping: {update_condition: {type: sometimes}}"), ConfigError);
  EXPECT_THROW(parse("mapping: {update_condition: {type: overlap, value: 2.0}}"), ConfigError);
  EXPECT_THROW(parse("mapping: {update_condition: {type: every_scan, value: 3}}"), ConfigError);
  EXPECT_THROW(parse("mapping: {reference: {radius: 50}}"), ConfigError);  // below r: the reading reaches 80 m
  // The window's buffer must cover how far a bound may lag (points would land in unloaded stored cells).
  EXPECT_NE(config_error("mapping: {buffer_cells: 0}").find("buffer_cells"), std::string::npos);
  EXPECT_THROW(parse("mapping: {buffer_cells: 2, rewindow_cells: 5}"), ConfigError);
  EXPECT_NO_THROW(parse("mapping: {buffer_cells: 1, rewindow_cells: 2}"));
}

TEST(MappingConfig, UpdateConditions) {
  MappingConfig c = parse("mapping: {update_condition: {type: distance, value: 2.5}}");
  EXPECT_EQ(c.update_condition, UpdateCondition::Distance);
  EXPECT_DOUBLE_EQ(c.update_value, 2.5);
  c = parse("mapping: {update_condition: {type: delay, value: 0.05}}");
  EXPECT_EQ(c.update_condition, UpdateCondition::Delay);
  c = parse("mapping: {update_condition: {type: overlap, value: 0.9}}");
  EXPECT_EQ(c.update_condition, UpdateCondition::Overlap);
  EXPECT_DOUBLE_EQ(c.update_value, 0.9);
}

TEST(MappingConfig, SensorRangeIsTheRegistrationRadius) {
  MappingConfig c = parse("mapping: {sensor_range: 80}");
  const registration::IcpConfig chain;  // Table 1's chain
  EXPECT_NO_THROW(resolve_shared_parameters(c, chain));
  EXPECT_EQ(c.input_filters.size(), 2u);  // the chain's two boxes
  c = parse("mapping: {sensor_range: 60}");
  const std::string range_error = resolve_error(c, chain);
  EXPECT_NE(range_error.find("sensor_range"), std::string::npos) << "'" << range_error << "'";
  // Explicit input filters are kept.
  c = parse("mapping: {input_filters: [{bounding_box: {x_min: -1, x_max: 1}}]}");
  EXPECT_TRUE(c.input_filters_given);
  resolve_shared_parameters(c, chain);
  EXPECT_EQ(c.input_filters.size(), 1u);
}

TEST(MappingConfig, SurfaceNormalsAreTheRegistrationReferencesNormals) {
  // n_n: the map's normals and a reference's computed normals are one Table 1 parameter.
  registration::IcpConfig registration;
  MappingConfig c = parse("mapping: {surface_normals: {knn: 15}}");
  EXPECT_NO_THROW(resolve_shared_parameters(c, registration));
  c = parse("mapping: {surface_normals: {knn: 10}}");
  const std::string e = resolve_error(c, registration);
  EXPECT_NE(e.find("n_n"), std::string::npos) << "'" << e << "'";
  EXPECT_NE(e.find("registration.reference.surface_normals"), std::string::npos) << "'" << e << "'";
  registration.reference.normals.knn = 10;
  EXPECT_NO_THROW(resolve_shared_parameters(c, registration));
}

#include <gtest/gtest.h>

#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

using namespace wiln;

namespace {
std::string error_of(const std::string& yaml) {
  try {
    teach_repeat::read_pipeline_config(config::Document::from_string(yaml), yaml);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(PipelineConfig, ShippedFileReadsEverySectionWithTable1Values) {
  const auto c = teach_repeat::load_pipeline_config((test::source_dir() / "config" / "wiln.yaml").string());
  EXPECT_DOUBLE_EQ(c.mapping.min_distance_new_point, 0.1);  // ρ
  EXPECT_DOUBLE_EQ(c.mapping.cell_size, 20.0);              // v_s
  EXPECT_EQ(c.mapping.surface_normals.knn, 15);              // n_n
  EXPECT_DOUBLE_EQ(c.mapping.dynamic_filter.threshold, 0.8); // τ_d
  EXPECT_DOUBLE_EQ(c.recorder.d_ref, 0.05);
  EXPECT_DOUBLE_EQ(c.controller.k, 0.4);
  EXPECT_DOUBLE_EQ(c.controller.K_h, 3.0);
  EXPECT_DOUBLE_EQ(c.controller.tau_w, 1.0);
  EXPECT_DOUBLE_EQ(c.controller.tau_g, 0.15);
  EXPECT_DOUBLE_EQ(c.localizer.icp.trimmed_ratio, 0.7);      // η_d
  EXPECT_EQ(c.repeat.init_sweeps, 3);
  EXPECT_FALSE(c.yaml.empty());
}

// config/profiles/one-core.yaml changes η_s and ρ only (BENCHMARKS.md measures what it buys and costs).
TEST(PipelineConfig, OneCoreProfileChangesOnlyTheSamplingAndTheMapDensity) {
  const auto p = teach_repeat::load_pipeline_config((test::source_dir() / "config" / "profiles" / "one-core.yaml").string());
  const auto d = teach_repeat::load_pipeline_config("");
  EXPECT_DOUBLE_EQ(p.mapping.min_distance_new_point, 0.2);
  double ratio = -1;
  ASSERT_EQ(p.localizer.icp.reading_filters.size(), d.localizer.icp.reading_filters.size());
  for (std::size_t i = 0; i < p.localizer.icp.reading_filters.size(); ++i) {
    EXPECT_EQ(p.localizer.icp.reading_filters[i]->name(), d.localizer.icp.reading_filters[i]->name());
    if (auto* r = dynamic_cast<const registration::RandomSamplingFilter*>(p.localizer.icp.reading_filters[i].get()))
      ratio = r->ratio();
  }
  EXPECT_DOUBLE_EQ(ratio, 0.15);
  EXPECT_EQ(p.mapping.surface_normals.knn, d.mapping.surface_normals.knn);
  EXPECT_DOUBLE_EQ(p.mapping.dynamic_filter.threshold, d.mapping.dynamic_filter.threshold);
  EXPECT_DOUBLE_EQ(p.mapping.cell_size, d.mapping.cell_size);
  EXPECT_DOUBLE_EQ(p.localizer.icp.trimmed_ratio, d.localizer.icp.trimmed_ratio);
  EXPECT_DOUBLE_EQ(p.controller.v_nom, d.controller.v_nom);
  EXPECT_DOUBLE_EQ(p.recorder.d_ref, d.recorder.d_ref);
}

TEST(PipelineConfig, DefaultsWithoutAFileAreTheSame) {
  const auto c = teach_repeat::load_pipeline_config("");
  EXPECT_DOUBLE_EQ(c.mapping.min_distance_new_point, 0.1);
  EXPECT_DOUBLE_EQ(c.controller.v_nom, 1.5);
  EXPECT_DOUBLE_EQ(c.repeat.checks.min_overlap, 0.35);
}

TEST(PipelineConfig, WrongKeysAndInconsistenciesAreErrorsNamingThem) {
  EXPECT_NE(error_of("repeat: {init_sweps: 3}\n").find("repeat.init_sweps"), std::string::npos);
  EXPECT_NE(error_of("repeat: {init_sweeps: 5, init_attempts: 2}\n").find("init_attempts"), std::string::npos);
  EXPECT_NE(error_of("teach: {localization: {min_overlap: 2}}\n").find("min_overlap"), std::string::npos);
  EXPECT_NE(error_of("mapping: {sensor_range: 50}\n").find("sensor_range"), std::string::npos);
  EXPECT_NE(error_of("path_following: {v_min: 2.0}\n").find("v_min"), std::string::npos);
  // n_n twice in the file (the map's normals, a reference's normals): one Table 1 parameter, checked equal.
  EXPECT_NE(error_of("mapping: {surface_normals: {knn: 10}}\n").find("mapping.surface_normals"), std::string::npos);
  EXPECT_NE(error_of("registration: {reference: {surface_normals: {knn: 10}}}\n").find("n_n"), std::string::npos);
  EXPECT_EQ(error_of("registration: {reference: {surface_normals: {knn: 10}}}\nmapping: {surface_normals: {knn: 10}}\n"), "no error");
  // The map database's section is read and checked with the rest (it used to be accepted unread).
  EXPECT_NE(error_of("store: {compression_levle: 3}\n").find("compression_levle"), std::string::npos);
  EXPECT_NE(error_of("store: {compression_level: 42}\n").find("compression_level"), std::string::npos);
  EXPECT_NE(error_of("store: {synchronous: sometimes}\n").find("synchronous"), std::string::npos);
}

TEST(PipelineConfig, StoreSectionReachesTheDatabase) {
  const auto shipped = teach_repeat::load_pipeline_config((test::source_dir() / "config" / "wiln.yaml").string());
  EXPECT_EQ(shipped.store.compression_level, 1);
  EXPECT_TRUE(shipped.store.synchronous_full);
  EXPECT_DOUBLE_EQ(shipped.store.busy_timeout, 10.0);
  const std::string yaml = "store: {compression_level: 6, synchronous: normal, busy_timeout: 2.5}\n";
  const auto c = teach_repeat::read_pipeline_config(config::Document::from_string(yaml), yaml);
  EXPECT_EQ(c.store.compression_level, 6);
  EXPECT_FALSE(c.store.synchronous_full);
  EXPECT_DOUBLE_EQ(c.store.busy_timeout, 2.5);
}

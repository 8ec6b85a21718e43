#pragma once
// What the closed-loop tests share: a taught stretch of a path in a generated world (the teach run once per
// test executable), and issue 6's acceptance bounds on a repeat.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>

#include "test_support.hpp"
#include "wiln/analysis/run_series.hpp"
#include "wiln/closed_loop/closed_loop.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

namespace wiln::test {

// The first `duration` s (2 s at rest, then the operator's drive) of path `path` of world seed `seed`, taught
// with the configuration file `config` (relative to the source folder) into map `map_name` of a database in a
// scratch folder, which is removed at exit.
struct TaughtRoad {
  sim::SimConfig sim;
  sim::World world;
  std::shared_ptr<const sim::Scene> scene;
  teach_repeat::PipelineConfig pipeline;
  std::filesystem::path dir, db;
  std::string map_name;
  closed_loop::RunOutcome teach;

  TaughtRoad(const std::string& name, sim::SimConfig sim_config, std::uint64_t seed, const std::string& config,
             const std::string& path, std::string map, double duration)
      : sim(std::move(sim_config)), map_name(std::move(map)) {
    world = sim::generate_world(sim.world, seed);
    scene = std::make_shared<const sim::Scene>(world);
    pipeline = teach_repeat::load_pipeline_config((source_dir() / config).string());
    dir = std::filesystem::temp_directory_path() / ("wiln_closed_loop_" + name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    db = dir / "maps.db";
    closed_loop::TeachRunOptions t;
    t.path = path;
    t.db = db;
    t.map_name = map_name;
    t.duration = duration;
    t.out = dir / "teach";
    teach = closed_loop::run_teach(world, sim, pipeline, t, scene);
  }
  ~TaughtRoad() {
    std::error_code ignored;  // at exit, after the results are printed: never throw from here
    std::filesystem::remove_all(dir, ignored);
  }
  // A repeat of the taught map from its start (`from_end` false) or from its end.
  closed_loop::RepeatRunOptions repeat_options(bool from_end = false) const {
    closed_loop::RepeatRunOptions r;
    r.db = db;
    r.map_name = map_name;
    r.from_end = from_end;
    return r;
  }
  // A repeat in the taught world with `precipitation` ("clear", "snowfall", ...) falling.
  closed_loop::RunOutcome repeat(const closed_loop::RepeatRunOptions& r,
                                 const std::string& precipitation = "clear") const {
    sim::SimConfig weather = sim;
    weather.weather.precipitation = precipitation;
    return closed_loop::run_repeat(world, weather, pipeline, r, scene);
  }
};

// The default simulator configuration (config/sim.yaml's values).
inline sim::SimConfig default_sim_config() { return sim::read_sim_config(config::Section(YAML::Node(), "sim")); }

// Issue 6's acceptance on a repeat: completed without intervention or collision, cross-track error ≤ 0.10 m
// median and ≤ 1.0 m max, both as the report measured it (estimated pose against the taught path) and
// physically (true pose against the true taught path).
inline void expect_repeat_meets_issue_bounds(const analysis::RunSummary& s, const char* what) {
  SCOPED_TRACE(what);
  EXPECT_TRUE(s.completed);
  EXPECT_EQ(s.collisions, 0);
  EXPECT_TRUE(s.interventions.empty()) << s.interventions.front().cause;
  EXPECT_LE(s.cross_track_median_m, 0.10);
  EXPECT_LE(s.cross_track_max_m, 1.0);
  EXPECT_LE(s.cross_track_true_median_m, 0.10);
  EXPECT_LE(s.cross_track_true_max_m, 1.0);
  std::printf("[ measured ] %s: %.1f m, cross-track median %.3f max %.3f m (true %.3f / %.3f), localization error "
              "median %.3f max %.3f m, %lld sweeps, processing median %.1f ms\n",
              what, s.distance_m, s.cross_track_median_m, s.cross_track_max_m, s.cross_track_true_median_m,
              s.cross_track_true_max_m, s.localization_error_median_m, s.localization_error_max_m,
              static_cast<long long>(s.sweeps), s.processing_ms_median);
}

}  // namespace wiln::test

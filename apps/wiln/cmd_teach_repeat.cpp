// `wiln teach` and `wiln repeat`: one WILN phase in a simulated world (issue 6, docs/teach_repeat.md).
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "progress.hpp"
#include "wiln/closed_loop/closed_loop.hpp"
#include "wiln/core/config.hpp"
#include "wiln/core/error.hpp"
#include "wiln/sim/world_io.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

namespace {

struct PhaseArgs {
  std::string world, recording, path = "C", db, name, weather, out, config, sim_config;
  double days_after = 0, duration = 0, intensity = -1;
  std::uint64_t seed = 1;
  bool from_end = false, replace = false, quiet = false;
};

wiln::sim::SimConfig sim_config(const PhaseArgs& a) {
  wiln::sim::SimConfig c;
  if (a.sim_config.empty()) {
    c = wiln::sim::read_sim_config(wiln::config::Section(YAML::Node(), "sim"));
  } else {
    YAML::Node root = wiln::config::load_file(a.sim_config);
    c = wiln::sim::read_sim_config(wiln::config::Section(root, "").child("sim"));
  }
  if (!a.weather.empty()) c.weather.precipitation = a.weather;
  if (a.intensity >= 0) c.weather.intensity = a.intensity;
  return c;
}

void print_summary(const char* phase, const wiln::closed_loop::RunOutcome& r) {
  const auto& s = r.summary;
  std::printf("%s '%s': %s, %.0f m in %.0f s (%lld sweeps, %.0f s wall), %zu interventions, %d collisions\n", phase,
              r.map_name.c_str(), s.completed ? "completed" : "NOT completed", s.distance_m, s.duration_s,
              static_cast<long long>(s.sweeps), r.wall_s, s.interventions.size(), s.collisions);
  std::printf("  cross-track median %.3f m, max %.3f m; localization error median %.3f m, p95 %.3f m, max %.3f m\n",
              s.cross_track_median_m, s.cross_track_max_m, s.localization_error_median_m, s.localization_error_p95_m,
              s.localization_error_max_m);
  std::printf("  processing per sweep: median %.1f ms, p99 %.1f ms (one core)\n", s.processing_ms_median,
              s.processing_ms_p99);
  for (const auto& i : s.interventions) std::printf("  intervention at %.0f m: %s\n", i.distance_m, i.cause.c_str());
  if (!r.folder.empty()) std::printf("  run folder: %s\n", r.folder.string().c_str());
}

int run_teach(const PhaseArgs& a) {
  if (!a.recording.empty())
    throw wiln::Error("teach --recording: teaching from a recording is not available yet; use --world");
  const auto pipeline = wiln::teach_repeat::load_pipeline_config(a.config);
  const auto world = wiln::sim::load_world(a.world);
  wiln::closed_loop::TeachRunOptions o;
  o.path = a.path;
  o.db = a.db;
  o.map_name = a.name;
  o.replace = a.replace;
  o.days_after = a.days_after;
  o.duration = a.duration;
  o.seed = a.seed;
  o.out = a.out;
  wiln::cli::ProgressBar bar(a.quiet);
  o.progress = [&](double f, const std::string& what) { bar.update(f, what); };
  const auto r = wiln::closed_loop::run_teach(world, sim_config(a), pipeline, o);
  bar.done();
  if (!a.quiet) print_summary("teach", r);
  return r.summary.completed || a.duration > 0 ? 0 : 1;
}

int run_repeat(const PhaseArgs& a) {
  if (!a.recording.empty())
    throw wiln::Error("repeat --recording: repeating along a recording is not available yet; use --world");
  const auto pipeline = wiln::teach_repeat::load_pipeline_config(a.config);
  const auto world = wiln::sim::load_world(a.world);
  wiln::closed_loop::RepeatRunOptions o;
  o.db = a.db;
  o.map_name = a.name;
  o.from_end = a.from_end;
  o.days_after = a.days_after;
  o.seed = a.seed;
  o.out = a.out;
  wiln::cli::ProgressBar bar(a.quiet);
  o.progress = [&](double f, const std::string& what) { bar.update(f, what); };
  const auto r = wiln::closed_loop::run_repeat(world, sim_config(a), pipeline, o);
  bar.done();
  if (!a.quiet) print_summary("repeat", r);
  return r.summary.completed ? 0 : 1;
}

void common_options(CLI::App* c, PhaseArgs& a) {
  auto* w = c->add_option("--world", a.world, "world folder from `wiln sim world`");
  auto* r = c->add_option("--recording", a.recording, "a recorded run folder (`wiln sim drive --out`) instead of a world");
  w->excludes(r);
  c->add_option("--db", a.db, "map database (SQLite file)")->required();
  c->add_option("--weather", a.weather, "precipitation during the run: clear, snowfall, rain or drizzle")
      ->check(CLI::IsMember({"clear", "snowfall", "rain", "drizzle"}));
  c->add_option("--intensity", a.intensity, "precipitation intensity, mm/h");
  c->add_option("--days-after", a.days_after, "days of snow accumulation before the run")->check(CLI::Range(0.0, 365.0));
  c->add_option("--seed", a.seed, "sensor-noise / operator seed");
  c->add_option("--config", a.config, "wiln YAML configuration (defaults: config/wiln.yaml)");
  c->add_option("--sim-config", a.sim_config, "YAML file with a 'sim:' section");
  c->add_option("--out", a.out, "run folder: per-sweep CSV and summary.json");
  c->add_flag("--quiet", a.quiet, "no progress bar or summary");
}

const wiln::cli::Registrar teach_reg{{"teach", [](CLI::App& app, int& exit_code) {
  auto a = std::make_shared<PhaseArgs>();
  CLI::App* c = app.add_subcommand("teach", "Teach: drive a path of a simulated world, building its map and reference path");
  common_options(c, *a);
  c->add_option("--path", a->path, "the world's path the operator drives: A, B or C")->check(CLI::IsMember({"A", "B", "C"}));
  c->add_option("--name", a->name, "map name in the database (default: the path's name)");
  c->add_flag("--replace", a->replace, "replace an existing map of that name");
  c->add_option("--duration", a->duration, "stop after S simulated seconds of driving")->check(CLI::Range(0.0, 1e6));
  c->callback([a, &exit_code] {
    if (a->world.empty() && a->recording.empty()) throw CLI::RequiredError("--world or --recording");
    exit_code = run_teach(*a);
  });
}}};

const wiln::cli::Registrar repeat_reg{{"repeat", [](CLI::App& app, int& exit_code) {
  auto a = std::make_shared<PhaseArgs>();
  CLI::App* c = app.add_subcommand("repeat", "Repeat: follow a taught path in a simulated world, localizing in its map");
  common_options(c, *a);
  c->add_option("--name", a->name, "map name in the database")->required();
  c->add_flag("--from-end", a->from_end, "start at the path's end and follow it back");
  c->callback([a, &exit_code] {
    if (a->world.empty() && a->recording.empty()) throw CLI::RequiredError("--world or --recording");
    exit_code = run_repeat(*a);
  });
}}};

}  // namespace

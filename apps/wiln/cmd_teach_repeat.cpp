// `wiln teach`, `wiln repeat` and `wiln localize`: one WILN phase in a simulated world, or replayed from a
// recorded drive (a simulator recording or a ROS 1 bag; issues 6 and 7, docs/teach_repeat.md).
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "bag_replay.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "progress.hpp"
#include "wiln/closed_loop/closed_loop.hpp"
#include "wiln/closed_loop/recording_replay.hpp"
#include "wiln/closed_loop/replay.hpp"
#include "wiln/core/config.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/sim/world_io.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

namespace {

struct PhaseArgs {
  std::string world, recording, path = "C", db, name, weather, out, config, sim_config, initial_pose;
  wiln::cli::BagReplayArgs bag;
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
  std::printf("  processing per sweep: median %.1f ms, p99 %.1f ms (wall clock)\n", s.processing_ms_median,
              s.processing_ms_p99);
  for (const auto& i : s.interventions) std::printf("  intervention at %.0f m: %s\n", i.distance_m, i.cause.c_str());
  if (!r.folder.empty()) std::printf("  run folder: %s\n", r.folder.string().c_str());
}

// Teach or offline localization from a simulator recording (--recording) or a ROS 1 bag (--bag).
int run_replay(const PhaseArgs& a, wiln::closed_loop::ReplayMode mode) {
  using namespace wiln;
  const bool teach = mode == closed_loop::ReplayMode::Teach;
  teach_repeat::PipelineConfig pipeline = teach_repeat::load_pipeline_config(a.config);
  closed_loop::ReplayOptions o;
  o.db = a.db;
  o.replace = a.replace;
  o.from_end = a.from_end;
  o.out = a.out;
  if (!a.initial_pose.empty()) o.initial_pose = parse_xyz_rpy(a.initial_pose);
  std::optional<cli::BagReplayPlan> plan;
  std::optional<closed_loop::RecordingManifest> manifest;
  if (!a.recording.empty()) {
    manifest = closed_loop::read_recording_manifest(a.recording);
    pipeline = closed_loop::with_robot_geometry(pipeline, manifest->base_lidar, manifest->base_imu, manifest->track_width);
    const auto path = manifest->run.count("path") ? manifest->run.at("path") : std::string("recorded");
    o.map_name = a.name.empty() ? path : a.name;
    o.path_label = path;
    o.condition = manifest->run.count("precipitation") ? manifest->run.at("precipitation") : "recorded";
    o.metadata.sensor = "Robosense RS-32 (wiln simulator recording)";
    // A map taught from a recording of a simulated world can be repeated in that world (closed loop).
    o.metadata.extra = {{"source", "wiln simulator recording " + a.recording},
                        {"world_seed", std::to_string(manifest->world_seed)},
                        {"world_hash", manifest->world_hash},
                        {"path", path}};
  } else {
    plan = cli::plan_bag_replay(a.bag, pipeline);
    pipeline = plan->pipeline;
    o.map_name = a.name;
    o.condition = "recorded";
    o.metadata.sensor = "PointCloud2 " + a.bag.points;
    o.metadata.extra = {{"source", "ROS 1 bag " + a.bag.bag}};
    if (!a.quiet)
      for (const auto& n : plan->notes) std::printf("bag: %s\n", n.c_str());
  }
  if (o.map_name.empty()) throw Error(std::string(teach ? "teach" : "localize") + " --bag: give the map's --name");
  o.metadata.cell_size = pipeline.mapping.cell_size;
  o.metadata.config_yaml = pipeline.yaml;
  closed_loop::Replay replay(mode, pipeline, o);
  cli::ProgressBar bar(a.quiet);
  const std::string what = (teach ? "teach " : "localize ") + o.map_name;
  cli::install_interrupt_handler();
  auto progress = [&](double f, const std::string& status) {
    cli::throw_if_interrupted(what);
    bar.update(f, what + ": " + status);
  };
  if (manifest) closed_loop::replay_recording(a.recording, replay, progress);
  else cli::replay_bag(*plan, replay, progress);
  const auto r = replay.finish();
  bar.done();
  const auto& c = replay.counts();
  if (!a.quiet) {
    print_summary(teach ? "teach" : "localize", r);
    std::printf("  sweeps: %lld received, %lld processed; dropped %lld before the start, %lld not covered by the "
                "prior, %lld empty, %lld after the end\n",
                static_cast<long long>(c.sweeps_received), static_cast<long long>(c.sweeps_processed),
                static_cast<long long>(c.dropped_before_start), static_cast<long long>(c.dropped_uncovered),
                static_cast<long long>(c.dropped_empty), static_cast<long long>(c.dropped_after_stop));
    if (c.sweeps_without_truth > 0)
      std::printf("  ground truth: %lld sweeps outside its coverage (their errors are unknown)%s\n",
                  static_cast<long long>(c.sweeps_without_truth),
                  teach && !c.truth_path_saved ? "; the true path was not stored with the map" : "");
  }
  if (c.sweeps_processed == 0) throw Error("no sweep could be processed (no IMU before the sweeps, or empty sweeps)");
  return teach || r.summary.completed ? 0 : 1;
}

// A phase in a simulated world: the options both phases share, a progress bar, the summary.
template <class Options, class Run>
wiln::closed_loop::RunOutcome run_in_world(const PhaseArgs& a, const char* phase, Options o, Run run) {
  const auto pipeline = wiln::teach_repeat::load_pipeline_config(a.config);
  const auto world = wiln::sim::load_world(a.world);
  o.db = a.db;
  o.map_name = a.name;
  o.days_after = a.days_after;
  o.seed = a.seed;
  o.out = a.out;
  wiln::cli::ProgressBar bar(a.quiet);
  wiln::cli::install_interrupt_handler();
  o.progress = [&](double f, const std::string& what) {
    wiln::cli::throw_if_interrupted(phase);
    bar.update(f, what);
  };
  const auto r = run(world, sim_config(a), pipeline, o);
  bar.done();
  if (!a.quiet) print_summary(phase, r);
  return r;
}

int run_teach(const PhaseArgs& a) {
  if (!a.recording.empty() || !a.bag.bag.empty()) return run_replay(a, wiln::closed_loop::ReplayMode::Teach);
  wiln::closed_loop::TeachRunOptions o;
  o.path = a.path;
  o.replace = a.replace;
  o.duration = a.duration;
  const auto r = run_in_world(a, "teach", o, [](const auto&... x) { return wiln::closed_loop::run_teach(x...); });
  return r.summary.completed || a.duration > 0 ? 0 : 1;
}

int run_repeat(const PhaseArgs& a) {
  if (!a.recording.empty() || !a.bag.bag.empty()) {
    // A recording cannot be steered: its "repeat" is the offline localization along the path.
    if (!a.quiet) std::printf("repeat of a recording: offline localization (`wiln localize`), commands not applied\n");
    return run_replay(a, wiln::closed_loop::ReplayMode::Localize);
  }
  wiln::closed_loop::RepeatRunOptions o;
  o.from_end = a.from_end;
  const auto r = run_in_world(a, "repeat", o, [](const auto&... x) { return wiln::closed_loop::run_repeat(x...); });
  return r.summary.completed ? 0 : 1;
}

// Where the sensor streams come from: a simulated world, a simulator recording, or a ROS 1 bag.
void source_options(CLI::App* c, PhaseArgs& a, bool with_world) {
  CLI::Option* w = with_world ? c->add_option("--world", a.world, "world folder from `wiln sim world`") : nullptr;
  auto* r = c->add_option("--recording", a.recording, "a recorded run folder (`wiln sim drive --out`)");
  auto* b = c->add_option("--bag", a.bag.bag, "a recorded drive as a ROS 1 bag (docs/ros.md)");
  r->excludes(b);
  if (w) w->excludes(r)->excludes(b);
  const char* g = "Bag";
  c->add_option("--points", a.bag.points, "bag: sensor_msgs/PointCloud2 topic")->capture_default_str()->group(g);
  c->add_option("--imu", a.bag.imu, "bag: sensor_msgs/Imu topic")->capture_default_str()->group(g);
  c->add_option("--odom", a.bag.odom, "bag: nav_msgs/Odometry wheel odometry (its twist), \"\" for none")
      ->capture_default_str()->group(g);
  c->add_option("--truth", a.bag.truth, "bag: nav_msgs/Odometry ground truth; auto = /ground_truth/odom if present")
      ->capture_default_str()->group(g);
  c->add_option("--base-frame", a.bag.base_frame, "bag: robot frame of the tf_static extrinsics")->capture_default_str()->group(g);
  c->add_option("--lidar-frame", a.bag.lidar_frame, "bag: lidar frame on tf_static")->capture_default_str()->group(g);
  c->add_option("--imu-frame", a.bag.imu_frame, "bag: IMU frame on tf_static")->capture_default_str()->group(g);
  c->add_flag("--record-time", a.bag.record_time, "bag: use record times instead of header stamps")->group(g);
  c->add_flag("--drop-out-of-order", a.bag.drop_out_of_order, "bag: drop (and count) out-of-order messages")->group(g);
}

void common_options(CLI::App* c, PhaseArgs& a) {
  source_options(c, a, true);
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
    if (a->world.empty() && a->recording.empty() && a->bag.bag.empty())
      throw CLI::RequiredError("--world, --recording or --bag");
    exit_code = run_teach(*a);
  });
}}};

const wiln::cli::Registrar repeat_reg{{"repeat", [](CLI::App& app, int& exit_code) {
  auto a = std::make_shared<PhaseArgs>();
  CLI::App* c = app.add_subcommand("repeat", "Repeat: follow a taught path in a simulated world, localizing in its map");
  common_options(c, *a);
  c->add_option("--name", a->name, "map name in the database")->required();
  c->add_flag("--from-end", a->from_end, "start at the path's end and follow it back");
  c->add_option("--initial-pose", a->initial_pose, "recording/bag: map pose at the start, \"x y z roll pitch yaw\"");
  c->callback([a, &exit_code] {
    if (a->world.empty() && a->recording.empty() && a->bag.bag.empty())
      throw CLI::RequiredError("--world, --recording or --bag");
    exit_code = run_repeat(*a);
  });
}}};

const wiln::cli::Registrar localize_reg{{"localize", [](CLI::App& app, int& exit_code) {
  auto a = std::make_shared<PhaseArgs>();
  CLI::App* c = app.add_subcommand(
      "localize", "Offline localization of a recorded drive against a taught map: errors along its path (§5.1)");
  source_options(c, *a, false);
  c->add_option("--db", a->db, "map database (SQLite file)")->required();
  c->add_option("--name", a->name, "map name in the database")->required();
  c->add_flag("--from-end", a->from_end, "the drive follows the path from its end");
  c->add_option("--initial-pose", a->initial_pose, "map pose at the start, \"x y z roll pitch yaw\" (default: the path's start)");
  c->add_option("--config", a->config, "wiln YAML configuration (defaults: config/wiln.yaml)");
  c->add_option("--out", a->out, "run folder: per-sweep CSV and summary.json");
  c->add_flag("--quiet", a->quiet, "no progress bar or summary");
  c->callback([a, &exit_code] {
    if (a->recording.empty() && a->bag.bag.empty()) throw CLI::RequiredError("--recording or --bag");
    exit_code = run_replay(*a, wiln::closed_loop::ReplayMode::Localize);
  });
}}};

}  // namespace

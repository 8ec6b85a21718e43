// `wiln sim world` and `wiln sim drive`: the boreal-forest simulator (issue 5, docs/sim.md).
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "wiln/core/config.hpp"
#include "wiln/core/error.hpp"
#include "wiln/sim/drive.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/sim/world_io.hpp"

#ifdef WILN_HAVE_ROS
#include "wiln/bag/sim_bag.hpp"
#endif

namespace {

wiln::sim::SimConfig load_config(const std::string& file) {
  if (file.empty()) return wiln::sim::read_sim_config(wiln::config::Section(YAML::Node(), "sim"));
  YAML::Node root = wiln::config::load_file(file);
  wiln::config::Section top(root, "");
  wiln::sim::SimConfig c = wiln::sim::read_sim_config(top.child("sim"));
  return c;  // other sections of a shared wiln.yaml belong to other modules: not checked here
}

struct WorldArgs {
  std::uint64_t seed = 1;
  std::string out, config;
  bool quiet = false;
};

struct DriveArgs {
  std::string world, path = "A", weather, out, config, bag;
  double intensity = -1, days_after = 0, duration = 0;
  std::uint64_t seed = 1;
  int sweep_stride = 1;
  bool no_sweeps = false, quiet = false, real_time = false;
};

int run_world(const WorldArgs& a) {
  const auto cfg = load_config(a.config);
  const auto t0 = std::chrono::steady_clock::now();
  const wiln::sim::World w = wiln::sim::generate_world(cfg.world, a.seed);
  const double gen = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  wiln::sim::save_world(w, a.out);
  if (!a.quiet) {
    std::printf("world seed %llu (hash %s) generated in %.1f s -> %s\n", static_cast<unsigned long long>(a.seed),
                wiln::sim::hex64(w.hash()).c_str(), gen, a.out.c_str());
    std::printf("  paths: A %.0f m, B %.0f m (shares A for %.0f m), C %.0f m round trip\n", w.paths.a.length(),
                w.paths.b.length(), w.paths.shared_length, w.paths.drive_path("C").length());
    std::printf("  %zu trees, %zu buildings, terrain %d x %d nodes at %.1f m; top view: %s/world.svg\n",
                w.trees.size(), w.buildings.size(), w.bare.nx(), w.bare.ny(), w.bare.resolution(), a.out.c_str());
  }
  return 0;
}

int run_drive(const DriveArgs& a) {
  auto cfg = load_config(a.config);
  if (!a.weather.empty()) cfg.weather.precipitation = a.weather;
  if (a.intensity >= 0) cfg.weather.intensity = a.intensity;
  if (a.real_time) cfg.real_time = true;
  const wiln::sim::World w = wiln::sim::load_world(a.world);
  wiln::sim::DriveOptions o;
  o.path = a.path;
  o.days_after = a.days_after;
  o.duration = a.duration;
  o.seed = a.seed;
  o.write_sweeps = !a.no_sweeps;
  o.sweep_stride = a.sweep_stride;
  if (!a.quiet)
    o.progress = [](double p, double t) {
      if (static_cast<long>(t) % 30 == 0) std::fprintf(stderr, "  t = %6.0f s  %5.1f %%\n", t, 100 * p);
    };
  const auto s = wiln::sim::run_drive(w, cfg, o, a.out);
  if (!a.quiet)
    std::printf("drove path %s (%.0f m) in %.1f s simulated, %.1f s wall: %lld sweeps, %.0f m driven, %d collisions, "
                "%d off-trail, %s -> %s\n",
                a.path.c_str(), s.path_length, s.duration, s.wall_seconds, static_cast<long long>(s.sweeps), s.distance,
                s.collisions, s.off_trail, s.completed ? "completed" : "NOT completed", a.out.c_str());
  if (!a.bag.empty()) {
    // The same recording as a ROS 1 bag (real robots' message types + ground truth; docs/ros.md).
#ifdef WILN_HAVE_ROS
    if (a.no_sweeps) throw wiln::Error("--bag: a bag needs the sweeps (drop --no-sweeps)");
    const auto b = wiln::bag::write_sim_bag(a.out, a.bag);
    if (!a.quiet)
      std::printf("  bag: %s (%lld clouds, %lld IMU, %lld wheel odometry, %lld ground truth)\n", a.bag.c_str(),
                  static_cast<long long>(b.clouds), static_cast<long long>(b.imu), static_cast<long long>(b.wheel_odom),
                  static_cast<long long>(b.ground_truth));
#else
    throw wiln::Error("--bag: this wiln was built without ROS support (run scripts/install-deps, then re-run CMake)");
#endif
  }
  return s.completed || a.duration > 0 ? 0 : 1;
}

const wiln::cli::Registrar reg{{"sim", [](CLI::App& app, int& exit_code) {
  CLI::App* sim = app.add_subcommand("sim", "Boreal-forest simulator: worlds, and recorded drives in them");
  sim->require_subcommand(1);

  auto wa = std::make_shared<WorldArgs>();
  CLI::App* world = sim->add_subcommand("world", "Generate a world from a seed; write its recipe, CSVs and a top-view SVG");
  world->add_option("--seed", wa->seed, "world seed (same seed and config -> the same world, bit for bit)");
  world->add_option("--out", wa->out, "output folder")->required();
  world->add_option("--config", wa->config, "YAML file with a 'sim:' section (defaults: config/sim.yaml)");
  world->add_flag("--quiet", wa->quiet, "no summary");
  world->callback([wa, &exit_code] { exit_code = run_world(*wa); });

  auto da = std::make_shared<DriveArgs>();
  CLI::App* drive = sim->add_subcommand("drive", "Drive a path with the scripted operator, recording every sensor");
  drive->add_option("--world", da->world, "world folder from `wiln sim world`")->required();
  drive->add_option("--path", da->path, "path to drive: A, B or C (C is a round trip)")
      ->check(CLI::IsMember({"A", "B", "C"}));
  drive->add_option("--weather", da->weather, "precipitation: clear, snowfall, rain or drizzle")
      ->check(CLI::IsMember({"clear", "snowfall", "rain", "drizzle"}));
  drive->add_option("--intensity", da->intensity, "precipitation intensity, mm/h (default from config: 1.5)");
  drive->add_option("--days-after", da->days_after, "days of snow accumulation since the world's teach state")
      ->check(CLI::Range(0.0, 365.0));
  drive->add_option("--duration", da->duration, "stop after S simulated seconds (default: at the path's end)")
      ->check(CLI::Range(0.0, 1e6));
  drive->add_option("--seed", da->seed, "sensor-noise and operator seed");
  drive->add_option("--config", da->config, "YAML file with a 'sim:' section");
  drive->add_option("--out", da->out, "run folder to create (docs/sim.md: recording format)")->required();
  drive->add_option("--bag", da->bag, "also write the recording as a ROS 1 bag (lz4; `wiln bag from-sim`)");
  drive->add_flag("--no-sweeps", da->no_sweeps, "do not write the PLY sweeps (index, poses and other sensors only)");
  drive->add_option("--sweep-stride", da->sweep_stride, "write every N-th sweep's PLY (all are indexed; 1.4 MB each)")
      ->check(CLI::Range(1, 1000000));
  drive->add_flag("--real-time", da->real_time, "pace the simulation to the wall clock");
  drive->add_flag("--quiet", da->quiet, "no progress or summary");
  drive->callback([da, &exit_code] { exit_code = run_drive(*da); });
}}};

}  // namespace

// `wiln bag info|prior|from-sim`: ROS 1 bags (docs/ros.md). Built with the ROS adapter (ros/bag) when CMake found the
// ROS 1 packages; otherwise `wiln bag` exists and says that this build has no ROS support.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "progress.hpp"
#include "wiln/core/error.hpp"

#ifdef WILN_HAVE_ROS
#include "wiln/bag/gnss.hpp"
#include "wiln/bag/reader.hpp"
#include "wiln/bag/sim_bag.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/prior/offline.hpp"
#endif

namespace {

#ifdef WILN_HAVE_ROS

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') o += '\\', o += c;
    else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else o += c;
  }
  return o + "\"";
}

struct InfoArgs {
  std::string bag;
  bool json = false;
};

int run_info(const InfoArgs& a) {
  const wiln::bag::BagInfo info = wiln::bag::bag_info(a.bag);
  if (!a.json) {
    std::cout << wiln::bag::format_info(info);
    return 0;
  }
  std::printf("{\"path\": %s, \"version\": \"%d.%d\", \"size_bytes\": %llu, \"start\": %.9f, \"end\": %.9f, "
              "\"duration\": %.9f, \"messages\": %lld, \"chunks\": {",
              json_string(info.path).c_str(), info.version_major, info.version_minor,
              static_cast<unsigned long long>(info.size_bytes), info.start_time, info.end_time, info.duration(),
              static_cast<long long>(info.messages));
  bool first = true;
  for (const auto& [c, n] : info.chunks) {
    std::printf("%s%s: %lld", first ? "" : ", ", json_string(c).c_str(), static_cast<long long>(n));
    first = false;
  }
  std::printf("}, \"topics\": [");
  first = true;
  for (const auto& t : info.topics) {
    std::printf("%s{\"name\": %s, \"type\": %s, \"messages\": %lld, \"connections\": %d, \"first\": %.9f, "
                "\"last\": %.9f, \"frequency\": %.4f}",
                first ? "" : ", ", json_string(t.name).c_str(), json_string(t.type).c_str(),
                static_cast<long long>(t.messages), t.connections, t.first_time, t.last_time, t.frequency());
    first = false;
  }
  std::printf("]}\n");
  return 0;
}

struct PriorArgs {
  std::string bag, imu = "/imu/data", odom, fix, config, out, robot_to_imu;
  bool record_time = false, drop_out_of_order = false, quiet = false;
};

int run_prior(const PriorArgs& a) {
  using namespace wiln;
  prior::PriorConfig cfg = a.config.empty() ? prior::read_prior_config(config::Section(YAML::Node(), "prior"))
                                            : prior::load_prior_config(a.config);
  if (!a.robot_to_imu.empty()) cfg.integrator.robot_to_imu = parse_xyz_rpy(a.robot_to_imu);
  bag::BagReader reader(a.bag);
  bag::Topics topics;
  topics.imu = a.imu;
  topics.odometry = a.odom;
  topics.fix = a.fix;
  bag::ReadOptions ro;
  ro.stamps = a.record_time ? bag::StampSource::Record : bag::StampSource::Header;
  ro.out_of_order = a.drop_out_of_order ? bag::OutOfOrder::Drop : bag::OutOfOrder::Error;
  cli::ProgressBar bar(a.quiet);
  ro.progress = [&](std::int64_t done, std::int64_t total) {
    bar.update(total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 1.0,
               std::to_string(done) + "/" + std::to_string(total) + " messages");
  };
  std::map<std::string, bag::TopicStats> stats;
  const bag::BagData data = reader.read_all(topics, ro, &stats);
  bar.done();
  prior::WheelData wheels;
  for (const auto& o : data.odometry) wheels.body.push_back(bag::to_body_velocity(o));
  prior::Warnings warnings;
  const prior::PriorIntegrator integ = prior::run_prior(data.imu, wheels, cfg.integrator, &warnings);
  const auto& traj = integ.trajectory();
  if (traj.empty()) throw Error(a.bag + ": too few IMU samples on " + a.imu + " to initialise the attitude");
  if (!a.out.empty()) prior::write_tum(a.out, traj);
  if (a.quiet) return 0;
  std::printf("prior: %zu poses %.3f .. %.3f s from %zu IMU + %zu odometry messages%s%s\n", traj.size(),
              traj.start_time(), traj.end_time(), data.imu.size(), data.odometry.size(),
              a.out.empty() ? "" : " -> ", a.out.c_str());
  for (const auto& [t, s] : stats)
    if (s.dropped_out_of_order + s.dropped_invalid > 0)
      std::printf("  %s: dropped %lld out-of-order, %lld invalid\n", t.c_str(),
                  static_cast<long long>(s.dropped_out_of_order), static_cast<long long>(s.dropped_invalid));
  if (!a.fix.empty()) {
    const bag::TrackComparison c = bag::compare_with_gnss(traj, data.fixes);
    std::printf("  vs GNSS %s: %d fixes over %.1f s, GNSS track %.1f m, prior %.1f m\n", a.fix.c_str(), c.matched,
                c.duration, c.gnss_length, c.prior_length);
    std::printf("    best-fit alignment (yaw %.1f deg): rms %.2f m, max %.2f m, final %.2f m\n",
                c.fit_yaw * 57.29577951308232, c.fit.rms, c.fit.max, c.fit.final);
    std::printf("    start alignment: rms %.2f m, max %.2f m, final %.2f m (%.1f %% of the track)\n", c.start.rms,
                c.start.max, c.start.final, 100.0 * c.start.final / std::max(c.gnss_length, 1e-9));
  }
  if (warnings.total() > 0) std::printf("  warnings: %s\n", warnings.summary().c_str());
  return 0;
}

struct FromSimArgs {
  std::string run, out, compression = "lz4";
  double epoch = 1e9;
  bool quiet = false;
};

int run_from_sim(const FromSimArgs& a) {
  wiln::bag::SimBagOptions o;
  o.epoch = a.epoch;
  o.compression = wiln::bag::compression_from_string(a.compression);
  wiln::cli::ProgressBar bar(a.quiet);
  o.progress = [&](double f) { bar.update(f, "writing " + a.out); };
  const wiln::bag::SimBagSummary s = wiln::bag::write_sim_bag(a.run, a.out, o);
  bar.done();
  if (!a.quiet)
    std::printf("%s: %lld messages, %.3f .. %.3f s: %lld clouds, %lld imu, %lld wheel odometry, %lld fixes, "
                "%lld ground truth\n",
                a.out.c_str(), static_cast<long long>(s.messages), s.start, s.end, static_cast<long long>(s.clouds),
                static_cast<long long>(s.imu), static_cast<long long>(s.wheel_odom), static_cast<long long>(s.fixes),
                static_cast<long long>(s.ground_truth));
  return 0;
}

#endif

const wiln::cli::Registrar reg{{"bag", [](CLI::App& app, int& exit_code) {
  CLI::App* sub = app.add_subcommand("bag", "ROS 1 bags: info, prior, from-sim (docs/ros.md)");
  sub->require_subcommand(1);
#ifdef WILN_HAVE_ROS
  {
    auto a = std::make_shared<InfoArgs>();
    CLI::App* s = sub->add_subcommand("info", "Topics, types, message counts and time span of a bag (like rosbag info)");
    s->add_option("bag", a->bag, "ROS 1 bag file")->required();
    s->add_flag("--json", a->json, "print one JSON object");
    s->callback([a, &exit_code] { exit_code = run_info(*a); });
  }
  {
    auto a = std::make_shared<PriorArgs>();
    CLI::App* s = sub->add_subcommand(
        "prior", "Localization prior (Madgwick IMU + wheel-odometry twist) from a bag; optionally against GNSS");
    s->add_option("bag", a->bag, "ROS 1 bag file")->required();
    s->add_option("--imu", a->imu, "sensor_msgs/Imu topic")->capture_default_str();
    s->add_option("--odom", a->odom, "nav_msgs/Odometry topic (wheel odometry; its twist is used)")->required();
    s->add_option("--fix", a->fix, "sensor_msgs/NavSatFix topic to compare the prior with");
    s->add_option("--config", a->config, "YAML file with a 'prior:' section (defaults: config/wiln.yaml)");
    s->add_option("--robot-to-imu", a->robot_to_imu, "T_robot_imu as \"x y z roll pitch yaw\" (overrides --config)");
    s->add_option("--out", a->out, "output trajectory, TUM text (written atomically)");
    s->add_flag("--record-time", a->record_time, "use the bag's record times instead of header stamps");
    s->add_flag("--drop-out-of-order", a->drop_out_of_order, "drop (and count) out-of-order messages instead of failing");
    s->add_flag("--quiet", a->quiet, "no progress bar, no summary");
    s->callback([a, &exit_code] { exit_code = run_prior(*a); });
  }
  {
    auto a = std::make_shared<FromSimArgs>();
    CLI::App* s = sub->add_subcommand(
        "from-sim", "Write a simulator run folder (wiln sim drive --out RUN) as a ROS 1 bag, with ground truth");
    s->add_option("run", a->run, "simulator run folder")->required();
    s->add_option("--out", a->out, "output bag (written atomically)")->required();
    s->add_option("--compression", a->compression, "chunk compression")
        ->check(CLI::IsMember({"none", "bz2", "lz4"}))
        ->capture_default_str();
    s->add_option("--epoch", a->epoch, "s added to the simulated clock (ROS time has no zero stamps)")
        ->capture_default_str();
    s->add_flag("--quiet", a->quiet, "no progress bar, no summary");
    s->callback([a, &exit_code] { exit_code = run_from_sim(*a); });
  }
#else
  sub->allow_extras();
  sub->require_subcommand(0);
  sub->callback([&exit_code] {
    std::cerr << "wiln: error: this wiln was built without ROS support (the ROS 1 packages were not found when it "
                 "was configured; run scripts/install-deps, then re-run CMake)\n";
    exit_code = 2;
  });
#endif
}}};

}  // namespace

// `wiln prior`: the localization prior (report §3.1) from IMU and wheel CSV files, written as TUM text.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/prior/offline.hpp"

namespace {

struct PriorArgs {
  std::string imu, wheels, config, out, frame = "robot";
  bool quiet = false;
};

int run(const PriorArgs& a) {
  using namespace wiln::prior;
  const PriorConfig cfg = a.config.empty() ? read_prior_config(wiln::config::Section(YAML::Node(), "prior"))
                                           : load_prior_config(a.config);
  const auto imu = read_imu_csv(a.imu);
  const auto wheels = read_wheels_csv(a.wheels);
  Warnings warnings;
  const PriorIntegrator integ = run_prior(imu, wheels, cfg.integrator, &warnings);
  const auto& traj = integ.trajectory();
  if (traj.empty()) throw wiln::Error(a.imu + ": too few IMU samples to initialise the attitude");
  const wiln::Isometry3 T_frame = a.frame == "lidar" ? cfg.robot_to_lidar
                                  : a.frame == "imu" ? cfg.integrator.robot_to_imu
                                                     : wiln::Isometry3::Identity();
  write_tum(a.out, traj, T_frame);
  if (!a.quiet) {
    const auto& st = integ.filter().stats();
    const wiln::Isometry3 last = traj.at(traj.end_time());
    const Eigen::Vector3d rpy = wiln::rpy_of(last.linear());
    std::printf("prior: %zu poses %.3f .. %.3f s (%s start) -> %s\n", traj.size(), traj.start_time(), traj.end_time(),
                integ.stationary_start() ? "stationary" : "moving", a.out.c_str());
    std::printf("  imu: %zu samples, rejected %lld non-finite + %lld out-of-order, %lld gaps (longest %.3f s), "
                "accel correction skipped %lld\n",
                imu.size(), static_cast<long long>(st.rejected_non_finite),
                static_cast<long long>(st.rejected_out_of_order), static_cast<long long>(st.gaps), st.longest_gap,
                static_cast<long long>(st.accel_skipped));
    std::printf("  wheels: %zu samples; final pose xyz %.3f %.3f %.3f m, rpy %.2f %.2f %.2f deg\n",
                wheels.wheels.size() + wheels.body.size(), last.translation().x(), last.translation().y(),
                last.translation().z(), rpy.x() * 57.29577951308232, rpy.y() * 57.29577951308232,
                rpy.z() * 57.29577951308232);
    if (warnings.total() > 0) std::printf("  warnings: %s\n", warnings.summary().c_str());
  }
  return 0;
}

const wiln::cli::Registrar reg{{"prior", [](CLI::App& app, int& exit_code) {
  auto args = std::make_shared<PriorArgs>();
  CLI::App* sub = app.add_subcommand("prior", "Localization prior (Madgwick IMU attitude + wheel odometry) to TUM");
  sub->add_option("--imu", args->imu, "IMU CSV (BorealTC imu_XX.csv layout or plain t,wx,wy,wz,ax,ay,az)")->required();
  sub->add_option("--wheels", args->wheels, "wheel CSV (BorealTC pro_XX.csv, plain t,v_left,v_right, or t,vx,wz)")
      ->required();
  sub->add_option("--config", args->config, "YAML file with a 'prior:' section (defaults: config/wiln.yaml)");
  sub->add_option("--out", args->out, "output trajectory, TUM text: t x y z qx qy qz qw per IMU sample")->required();
  sub->add_option("--frame", args->frame, "frame whose pose is written: robot | lidar | imu")
      ->check(CLI::IsMember({"robot", "lidar", "imu"}));
  sub->add_flag("--quiet", args->quiet, "no summary on stdout");
  sub->callback([args, &exit_code] { exit_code = run(*args); });
}}};

}  // namespace

// Registers a synthetic corner scene against itself moved by a known transform, through the installed
// library, with the shipped configuration: prints the error of the recovered transform.
#include <cstdio>
#include <random>

#include "wiln/core/config.hpp"
#include "wiln/core/point_cloud.hpp"
#include "wiln/registration/icp.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer CONFIG.yaml\n");
    return 2;
  }
  // Ground, two walls and a post: constrained in every direction.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-10, 10), h(0, 4);
  wiln::PointCloud::Points pts(3, 12000);
  for (int i = 0; i < 12000; ++i) {
    const int k = i % 4;
    if (k == 0) pts.col(i) << static_cast<float>(u(rng)), static_cast<float>(u(rng)), 0.0f;
    if (k == 1) pts.col(i) << 10.0f, static_cast<float>(u(rng)), static_cast<float>(h(rng));
    if (k == 2) pts.col(i) << static_cast<float>(u(rng)), 10.0f, static_cast<float>(h(rng));
    if (k == 3) {
      const double a = u(rng) * 0.314;
      pts.col(i) << static_cast<float>(3 + 0.3 * std::cos(a)), static_cast<float>(-2 + 0.3 * std::sin(a)),
          static_cast<float>(h(rng));
    }
  }
  wiln::PointCloud reference(pts);
  wiln::Isometry3 truth = wiln::Isometry3::Identity();
  truth.translation() << 0.3, -0.2, 0.05;
  truth.linear() = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  wiln::PointCloud reading((truth.inverse().cast<float>() * pts.colwise().homogeneous()).eval());
  const YAML::Node root = wiln::config::load_file(argv[1]);
  wiln::registration::Icp icp(wiln::registration::read_icp_config(wiln::config::Section(root, "").child("registration")));
  icp.set_reference(reference);
  const auto r = icp.register_reading(reading);
  const double err = (r.transform.translation() - truth.translation()).norm();
  std::printf("stop: %s, iterations %d, translation error %.5f m\n", r.usable() ? "usable" : "failed", r.iterations, err);
  return r.usable() && err < 0.01 ? 0 : 1;
}

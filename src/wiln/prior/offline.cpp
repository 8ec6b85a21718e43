#include "wiln/prior/offline.hpp"

#include <cstdio>

#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"

namespace wiln::prior {

PriorIntegrator run_prior(const std::vector<ImuSample>& imu, const WheelData& wheels, const IntegratorOptions& options,
                          Warnings* warnings) {
  PriorIntegrator integ(options, warnings);
  std::size_t w = 0, b = 0;
  for (const auto& s : imu) {
    while (w < wheels.wheels.size() && wheels.wheels[w].t <= s.t) integ.add_wheels(wheels.wheels[w++]);
    while (b < wheels.body.size() && wheels.body[b].t <= s.t) integ.add_body_velocity(wheels.body[b++]);
    integ.add_imu(s);
  }
  while (w < wheels.wheels.size()) integ.add_wheels(wheels.wheels[w++]);
  while (b < wheels.body.size()) integ.add_body_velocity(wheels.body[b++]);
  integ.finish();
  return integ;
}

void write_tum(const std::filesystem::path& path, const TrajectoryBuffer& trajectory, const Isometry3& T_robot_frame) {
  std::string text;
  char buf[256];
  for (const auto& p : trajectory.poses()) {
    const Isometry3 T = p.isometry() * T_robot_frame;
    const Eigen::Quaterniond q(T.linear());
    const Eigen::Vector3d& x = T.translation();
    std::snprintf(buf, sizeof buf, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", p.t, x.x(), x.y(), x.z(), q.x(), q.y(),
                  q.z(), q.w());
    text += buf;
  }
  io::write_text_atomic(path, text);
}

}  // namespace wiln::prior

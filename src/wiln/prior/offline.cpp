#include "wiln/prior/offline.hpp"

#include <cstdio>
#include <fstream>

#include "wiln/core/error.hpp"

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
  return integ;
}

void write_tum(const std::filesystem::path& path, const TrajectoryBuffer& trajectory, const Isometry3& T_robot_frame) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw FileError::whole(path.string(), "cannot open for writing");
    char buf[256];
    for (const auto& p : trajectory.poses()) {
      const Isometry3 T = p.isometry() * T_robot_frame;
      const Eigen::Quaterniond q(T.linear());
      const Eigen::Vector3d& x = T.translation();
      std::snprintf(buf, sizeof buf, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", p.t, x.x(), x.y(), x.z(), q.x(), q.y(),
                    q.z(), q.w());
      out << buf;
    }
    out.flush();
    if (!out) throw FileError::whole(path.string(), "write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw FileError::whole(path.string(), "cannot rename the temporary file: " + ec.message());
}

}  // namespace wiln::prior

#include "wiln/ros/convert.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "wiln/core/error.hpp"

namespace wiln::rosmsg {

ros::Time to_ros_time(double t, const std::string& what) {
  if (!std::isfinite(t) || t < 1e-9 || t > 4294967295.0)
    throw Error(what + ": time " + std::to_string(t) +
                " s is outside ROS time (1 ns .. 2^32 s); shift the clock (e.g. an epoch offset)");
  ros::Time r;
  r.sec = static_cast<std::uint32_t>(std::floor(t));
  r.nsec = static_cast<std::uint32_t>(std::llround((t - std::floor(t)) * 1e9));
  if (r.nsec >= 1000000000u) r.sec += 1, r.nsec -= 1000000000u;
  return r;
}

Isometry3 isometry(double x, double y, double z, double qx, double qy, double qz, double qw) {
  Eigen::Quaterniond q(qw, qx, qy, qz);
  const double n = q.norm();
  Isometry3 T = Isometry3::Identity();
  if (n > 1e-9 && std::isfinite(n)) T.linear() = Eigen::Quaterniond(q.coeffs() / n).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

PointCloud2 to_point_cloud2(const PointCloud& cloud, const std::string& what) {
  PointCloud2 msg;
  msg.header.stamp = to_ros_time(cloud.stamp, what);
  msg.header.frame_id = cloud.frame;
  msg.height = 1;
  msg.width = static_cast<std::uint32_t>(cloud.size());
  msg.is_bigendian = 0;
  msg.is_dense = 1;
  struct Src {
    const float* row;  // element i at data[i * stride + r]
    int r, stride;
    std::uint8_t type;
  };
  std::vector<Src> srcs;
  auto add_field = [&](const std::string& name, std::uint8_t type) {
    PointField f;
    f.name = name;
    f.offset = msg.point_step;
    f.datatype = type;
    f.count = 1;
    msg.fields.push_back(f);
    msg.point_step += type == 4 ? 2 : 4;
  };
  for (int r = 0; r < 3; ++r) {
    static const char* const kAxes[] = {"x", "y", "z"};
    add_field(kAxes[r], 7);
    srcs.push_back({cloud.points().data(), r, 3, 7});
  }
  for (const auto& d : cloud.descriptors()) {
    const bool ring = d.name == descriptor::kRing && d.dim() == 1;
    for (int r = 0; r < d.dim(); ++r) {
      add_field(d.dim() == 1 ? d.name : d.name + "_" + std::to_string(r), ring ? 4 : 7);
      srcs.push_back({d.data.data(), r, d.dim(), ring ? std::uint8_t{4} : std::uint8_t{7}});
    }
  }
  msg.row_step = msg.point_step * msg.width;
  msg.data.resize(static_cast<std::size_t>(msg.row_step));
  std::uint8_t* out = msg.data.data();
  for (PointCloud::Index i = 0; i < cloud.size(); ++i) {
    for (std::size_t f = 0; f < srcs.size(); ++f) {
      const float v = srcs[f].row[i * srcs[f].stride + srcs[f].r];
      std::uint8_t* p = out + static_cast<std::size_t>(i) * msg.point_step + msg.fields[f].offset;
      if (srcs[f].type == 4) {
        const std::uint16_t u = static_cast<std::uint16_t>(std::clamp(std::lround(v), 0L, 65535L));
        std::memcpy(p, &u, 2);
      } else {
        std::memcpy(p, &v, 4);
      }
    }
  }
  return msg;
}

}  // namespace wiln::rosmsg

#pragma once
// A small analytic ray caster for the mapping tests: planes, axis-aligned boxes, vertical cylinders and spheres
// scanned by an RS-32-like spinning lidar (the report's sensor, §4.1: 32 beams from −25° to +15°, 0.2° azimuth
// steps, 2 cm range noise). Exact geometry, so the tests know the true surface of every point.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"

namespace wiln::test {

struct Plane {
  Eigen::Vector3d point, normal;  // normal unit
};
struct Box {
  Eigen::Vector3d min, max;
};
struct Cylinder {  // vertical
  Eigen::Vector2d centre;
  double radius, z0, z1;
};
struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};

struct Scene {
  std::vector<Plane> planes;
  std::vector<Box> boxes;
  std::vector<Cylinder> cylinders;
  std::vector<Sphere> spheres;

  // Nearest hit along o + t·d (d unit), t in (t_min, t_max); +inf when none.
  double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min = 0.4, double t_max = 200.0) const {
    double best = std::numeric_limits<double>::infinity();
    auto consider = [&](double t) {
      if (t > t_min && t < t_max && t < best) best = t;
    };
    for (const Plane& p : planes) {
      const double den = p.normal.dot(d);
      if (std::abs(den) < 1e-12) continue;
      consider(p.normal.dot(p.point - o) / den);
    }
    for (const Box& b : boxes) {
      double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
      bool miss = false;
      for (int a = 0; a < 3 && !miss; ++a) {
        if (std::abs(d[a]) < 1e-15) {
          if (o[a] < b.min[a] || o[a] > b.max[a]) miss = true;
          continue;
        }
        double ta = (b.min[a] - o[a]) / d[a], tb = (b.max[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (t0 > t1) miss = true;
      }
      if (!miss) consider(t0 > t_min ? t0 : t1);
    }
    for (const Cylinder& c : cylinders) {
      const Eigen::Vector2d oc(o.x() - c.centre.x(), o.y() - c.centre.y());
      const double a = d.x() * d.x() + d.y() * d.y();
      if (a < 1e-15) continue;
      const double b = 2 * (oc.x() * d.x() + oc.y() * d.y());
      const double cc = oc.squaredNorm() - c.radius * c.radius;
      const double disc = b * b - 4 * a * cc;
      if (disc < 0) continue;
      const double sq = std::sqrt(disc);
      for (const double t : {(-b - sq) / (2 * a), (-b + sq) / (2 * a)}) {
        const double z = o.z() + t * d.z();
        if (z >= c.z0 && z <= c.z1 && t > t_min) {
          consider(t);
          break;
        }
      }
    }
    for (const Sphere& s : spheres) {
      const Eigen::Vector3d oc = o - s.centre;
      const double b = oc.dot(d), c = oc.squaredNorm() - s.radius * s.radius;
      const double disc = b * b - c;
      if (disc < 0) continue;
      const double sq = std::sqrt(disc);
      if (-b - sq > t_min)
        consider(-b - sq);
      else
        consider(-b + sq);
    }
    return best;
  }
};

// RS-32 beam elevations (nominal datasheet layout, degrees), as the simulator uses.
inline const std::vector<double>& rs32_elevations_deg() {
  static const std::vector<double> e = {-25.0, -15.639, -11.31, -8.843, -7.254, -6.148, -5.333, -4.667,
                                        -4.0,  -3.667,  -3.333, -3.0,   -2.667, -2.333, -2.0,   -1.667,
                                        -1.333, -1.0,   -0.667, -0.333, 0.0,    0.333,  0.667,  1.0,
                                        1.333, 1.667,   2.333,  3.333,  4.667,  7.0,    10.333, 15.0};
  return e;
}

struct ScanOptions {
  double azimuth_step_deg = 0.2;  // 1800 columns
  double range_noise = 0.02;      // 1σ, m
  double max_range = 200.0;
  double min_range = 0.4;
};

// One sweep from pose T_world_sensor (no motion during the sweep: a deskewed scan). Points in the sensor frame,
// with a `ring` descriptor. Column-major order (as a spinning lidar outputs them).
inline PointCloud scan_scene(const Scene& scene, const Isometry3& T_world_sensor, std::mt19937_64& rng,
                             const ScanOptions& opt = {}) {
  const auto& elev = rs32_elevations_deg();
  const int cols = static_cast<int>(std::lround(360.0 / opt.azimuth_step_deg));
  std::normal_distribution<double> noise(0.0, opt.range_noise);
  std::vector<Eigen::Vector3f> pts;
  std::vector<float> rings;
  pts.reserve(static_cast<std::size_t>(cols) * elev.size());
  const Eigen::Vector3d o = T_world_sensor.translation();
  const Eigen::Matrix3d R = T_world_sensor.linear();
  for (int c = 0; c < cols; ++c) {
    const double az = -M_PI + (c + 0.5) * 2 * M_PI / cols;
    for (std::size_t b = 0; b < elev.size(); ++b) {
      const double el = elev[b] * M_PI / 180.0;
      const Eigen::Vector3d ds(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const double t = scene.cast(o, R * ds, opt.min_range, opt.max_range);
      if (!std::isfinite(t)) continue;
      const double tr = t + (opt.range_noise > 0 ? noise(rng) : 0.0);
      pts.push_back((ds * tr).cast<float>());
      rings.push_back(static_cast<float>(b));
    }
  }
  PointCloud cloud(static_cast<Eigen::Index>(pts.size()));
  auto& ring = cloud.add_descriptor(descriptor::kRing, 1);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    cloud.points().col(static_cast<Eigen::Index>(i)) = pts[i];
    ring(0, static_cast<Eigen::Index>(i)) = rings[i];
  }
  return cloud;
}

// A pose at (x, y, z) with yaw, sensor level.
inline Isometry3 pose_xyz_yaw(double x, double y, double z, double yaw) { return from_xyz_rpy(x, y, z, 0, 0, yaw); }

// A yard: ground z = 0, four walls 40 m apart (3 m high), a few boxes and trunks.
inline Scene yard_scene() {
  Scene s;
  s.planes.push_back({Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()});
  s.boxes.push_back({Eigen::Vector3d(-20.5, -20, 0), Eigen::Vector3d(-20, 20, 3)});
  s.boxes.push_back({Eigen::Vector3d(20, -20, 0), Eigen::Vector3d(20.5, 20, 3)});
  s.boxes.push_back({Eigen::Vector3d(-20, -20.5, 0), Eigen::Vector3d(20, -20, 3)});
  s.boxes.push_back({Eigen::Vector3d(-20, 20, 0), Eigen::Vector3d(20, 20.5, 3)});
  s.boxes.push_back({Eigen::Vector3d(6, 4, 0), Eigen::Vector3d(8, 7, 1.5)});
  s.boxes.push_back({Eigen::Vector3d(-9, -8, 0), Eigen::Vector3d(-6, -6, 2.5)});
  s.cylinders.push_back({Eigen::Vector2d(3, -6), 0.3, 0, 6});
  s.cylinders.push_back({Eigen::Vector2d(-4, 7), 0.25, 0, 6});
  s.cylinders.push_back({Eigen::Vector2d(12, -12), 0.4, 0, 8});
  return s;
}

}  // namespace wiln::test

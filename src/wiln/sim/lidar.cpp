#include "wiln/sim/lidar.hpp"

#include <algorithm>
#include <cmath>

#include "wiln/core/error.hpp"
#include "wiln/sim/movers.hpp"
#include "wiln/sim/scene.hpp"

namespace wiln::sim {
namespace {

// Slab test: does the ray o + t·d (t > 0) enter the box before `tmax`?
bool ray_hits_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Matrix<double, 6, 1>& box) {
  double t0 = 1e-6, t1 = 1e9;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (o[k] < box[k] || o[k] > box[k + 3]) return false;
      continue;
    }
    double a = (box[k] - o[k]) / d[k], b = (box[k + 3] - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

Lidar::Lidar(const LidarConfig& config, std::uint64_t seed, const Eigen::Matrix<double, 6, 1>& body_box)
    : config_(config), rng_(seed, stream::kLidar), T_base_lidar_(parse_xyz_rpy(config.extrinsic)) {
  for (double e : config.elevations_deg) elev_.push_back(e * M_PI / 180.0);
  std::sort(elev_.begin(), elev_.end());
  columns_ = static_cast<int>(std::lround(360.0 / config.azimuth_step_deg));
  if (columns_ < 1) throw Error("sim: lidar azimuth step too large");
  for (int c = 0; c < columns_; ++c) {
    // Azimuth increases counter-clockwise from +x; a sweep starts and ends behind the sensor (−x), as
    // spinning lidars usually cut their sweep away from the direction of travel.
    const double az = M_PI + 2 * M_PI * c / columns_;
    cos_az_.push_back(static_cast<float>(std::cos(az)));
    sin_az_.push_back(static_cast<float>(std::sin(az)));
  }
  for (double e : elev_) {
    cos_el_.push_back(static_cast<float>(std::cos(e)));
    sin_el_.push_back(static_cast<float>(std::sin(e)));
  }
  masked_.assign(static_cast<size_t>(columns_) * elev_.size(), 0);
  if (config.self_mask) {
    const Eigen::Vector3d o = T_base_lidar_.translation();
    for (int c = 0; c < columns_; ++c)
      for (int b = 0; b < beams(); ++b) {
        const Eigen::Vector3d d = T_base_lidar_.linear() * Eigen::Vector3d(cos_el_[b] * cos_az_[c], cos_el_[b] * sin_az_[c], sin_el_[b]);
        masked_[static_cast<size_t>(c) * beams() + b] = ray_hits_box(o, d, body_box) ? 1 : 0;
      }
  }
}

PointCloud Lidar::sweep(const Scene& scene, double t0, const std::function<Isometry3(double)>& base_pose,
                        const Precipitation* weather, const Movers* movers) {
  const int nb = beams();
  PointCloud cloud(static_cast<PointCloud::Index>(columns_) * nb);
  // Add every descriptor before taking references: adding one may reallocate the others (point_cloud.hpp).
  cloud.add_descriptor(descriptor::kTime, 1);
  cloud.add_descriptor(descriptor::kRing, 1);
  cloud.add_descriptor(descriptor::kIntensity, 1);
  auto& time = cloud.descriptor(descriptor::kTime);
  auto& ring = cloud.descriptor(descriptor::kRing);
  auto& inten = cloud.descriptor(descriptor::kIntensity);
  auto& pts = cloud.points();
  const double dt_col = period() / columns_;
  const bool precip = weather && weather->active();
  PointCloud::Index n = 0;
  Scene::Packet pk;
  int beam_of[16];
  float range_noise[16];
  const bool moving = movers && !movers->empty();
  std::vector<MoverBox> boxes, near;
  for (int c = 0; c < columns_; ++c) {
    const double t = c * dt_col;
    // Movers' boxes every 8 columns (0.44 ms: a car at 5 m/s moves 2 mm), so that 20 movers cost little.
    if (moving && c % 8 == 0) boxes = movers->boxes(t0 + t);
    const Isometry3 T = base_pose(t0 + t) * T_base_lidar_;
    const Eigen::Matrix3f R = T.linear().cast<float>();
    const Eigen::Vector3f o = T.translation().cast<float>();
    if (moving) {
      // A column's rays lie in one plane through the sensor (normal R·(−sin az, cos az, 0)) and point to the
      // side of +R·(cos az, sin az, 0): only movers whose bounding sphere meets that half-plane can be hit.
      const Eigen::Vector3f n = R * Eigen::Vector3f(-sin_az_[c], cos_az_[c], 0);
      const Eigen::Vector3f fwd = R * Eigen::Vector3f(cos_az_[c], sin_az_[c], 0);
      near.clear();
      for (const MoverBox& b : boxes) {
        const Eigen::Vector3f oc = b.base.cast<float>() + Eigen::Vector3f(0, 0, static_cast<float>(b.height / 2)) - o;
        const auto radius = static_cast<float>(std::sqrt(b.half_length * b.half_length + b.half_width * b.half_width +
                                                         b.height * b.height / 4)) + 0.01f;
        if (std::abs(oc.dot(n)) <= radius && oc.dot(fwd) >= -radius) near.push_back(b);
      }
    }
    for (int b0 = 0; b0 < nb; b0 += 16) {
      pk.count = 0;
      for (int b = b0; b < std::min(nb, b0 + 16); ++b) {
        ++stats_.rays;
        if (masked_[static_cast<size_t>(c) * nb + b]) {
          ++stats_.self_masked;
          continue;
        }
        const int k = pk.count++;
        const Eigen::Vector3f d = R * Eigen::Vector3f(cos_el_[b] * cos_az_[c], cos_el_[b] * sin_az_[c], sin_el_[b]);
        pk.ox[k] = o.x(), pk.oy[k] = o.y(), pk.oz[k] = o.z();
        pk.dx[k] = d.x(), pk.dy[k] = d.y(), pk.dz[k] = d.z();
        beam_of[k] = b;
      }
      if (pk.count == 0) continue;
      scene.cast(pk, static_cast<float>(config_.min_range), static_cast<float>(config_.max_range));
      if (!near.empty())
        for (int k = 0; k < pk.count; ++k) {
          float cosi = 1;
          Material mat = Material::Vehicle;
          const float rb = cast_boxes(near, o, Eigen::Vector3f(pk.dx[k], pk.dy[k], pk.dz[k]),
                                      static_cast<float>(config_.min_range),
                                      std::min(pk.range[k], static_cast<float>(config_.max_range)), &cosi, &mat);
          if (rb < pk.range[k]) pk.range[k] = rb, pk.cos_incidence[k] = cosi, pk.material[k] = mat;
        }
      for (int k = 0; k < pk.count; ++k) range_noise[k] = static_cast<float>(rng_.normal() * config_.range_noise);
      for (int k = 0; k < pk.count; ++k) {
        float r = pk.range[k], intensity = 0;
        const Material m = pk.material[k];
        const bool surface = std::isfinite(r) && m != Material::Water;  // calm water: specular, no return
        std::optional<Precipitation::Return> flake;
        if (precip) flake = weather->sample(rng_, surface ? r : 1e9f);
        if (flake) {
          r = flake->range;
          intensity = flake->intensity;
          ++stats_.precipitation;
        } else if (surface) {
          r += range_noise[k];
          // Reflectivity × a Lambertian-ish incidence term; RS-32 intensities are calibrated to 0–255.
          intensity = 255.0f * reflectivity(m) * (0.35f + 0.65f * pk.cos_incidence[k]);
        } else {
          continue;
        }
        if (r < config_.min_range) continue;
        const int b = beam_of[k];
        pts(0, n) = r * cos_el_[b] * cos_az_[c];
        pts(1, n) = r * cos_el_[b] * sin_az_[c];
        pts(2, n) = r * sin_el_[b];
        time(0, n) = static_cast<float>(t);
        ring(0, n) = static_cast<float>(b);
        inten(0, n) = std::clamp(intensity, 0.0f, 255.0f);
        ++n;
      }
    }
  }
  cloud.resize(n);
  stats_.returns += n;
  cloud.stamp = t0;
  cloud.frame = "lidar";
  return cloud;
}

}  // namespace wiln::sim

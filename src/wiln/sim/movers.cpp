#include "wiln/sim/movers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "wiln/sim/rng.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {

Movers::Movers(const World& world, const MoversConfig& c) : world_(&world) {
  Rng r(world.seed, stream::kMovers);
  for (int k = 0; k < c.count; ++k) {
    Mover m;
    const bool car = r.uniform() < c.car_fraction;
    const Path* p = car ? &world.paths.c : world.paths.all()[r.below(3)];
    if (p->points.size() < 2) continue;  // a world without paths (flat test worlds) has nowhere to walk
    m.kind = car ? "car" : "person";
    if (car) m.length = 4.6, m.width = 1.8, m.height = 1.5;  // a pickup-sized car
    m.path = *p;
    const double window = std::min(c.window, p->length());
    m.arc0 = r.uniform(0, p->length() - window);
    m.arc1 = m.arc0 + window;
    // Walkers ±25 % around the mean pace, cars likewise; keep to the right half of the path.
    m.speed = (car ? c.car_speed : c.person_speed) * r.uniform(0.75, 1.25);
    m.phase = r.uniform(0, 2 * window);
    const double half = 0.5 * p->width_at(0.5 * (m.arc0 + m.arc1));
    m.offset = -std::max(0.0, r.uniform(0.2, 0.8) * (half - 0.5 * m.width));
    movers_.push_back(std::move(m));
  }
}

Movers::Movers(const World& world, std::vector<Mover> movers) : world_(&world), movers_(std::move(movers)) {}

MoverBox Movers::box(std::size_t k, double t) const {
  const Mover& m = movers_[k];
  const double window = m.arc1 - m.arc0;
  // Back and forth: distance travelled folded into [0, 2·window).
  const double d = window > 0 ? std::fmod(std::fmod(m.phase + m.speed * t, 2 * window) + 2 * window, 2 * window) : 0;
  const bool back = d > window;
  const double arc = m.arc0 + (back ? 2 * window - d : d);
  const double h = m.path.heading_at(arc) + (back ? M_PI : 0);
  // Offsets are to the mover's right in its direction of travel (people keep right).
  const double side = back ? -m.offset : m.offset;
  const double hp = m.path.heading_at(arc);
  const Eigen::Vector2d xy = m.path.at(arc) + side * Eigen::Vector2d(-std::sin(hp), std::cos(hp));
  MoverBox b;
  b.base = Eigen::Vector3d(xy.x(), xy.y(), world_ ? world_->ground_height(xy) : 0.0);
  b.yaw = h;
  b.half_length = m.length / 2;
  b.half_width = m.width / 2;
  b.height = m.height;
  b.material = m.kind == "car" ? Material::Vehicle : Material::Wall;
  b.kind = m.kind == "car" ? "car" : "person";
  return b;
}

std::vector<MoverBox> Movers::boxes(double t) const {
  std::vector<MoverBox> out;
  out.reserve(movers_.size());
  for (std::size_t k = 0; k < movers_.size(); ++k) out.push_back(box(k, t));
  return out;
}

float cast_boxes(const std::vector<MoverBox>& boxes, const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tnear,
                 float tfar, float* cos_incidence, Material* material) {
  float best = std::numeric_limits<float>::infinity();
  for (const MoverBox& b : boxes) {
    // Bounding-sphere rejection first: most rays pass nowhere near a mover.
    const Eigen::Vector3f c = b.base.cast<float>() + Eigen::Vector3f(0, 0, static_cast<float>(b.height / 2));
    const Eigen::Vector3f oc = c - o;
    const auto radius = static_cast<float>(std::sqrt(b.half_length * b.half_length + b.half_width * b.half_width +
                                                     b.height * b.height / 4));
    const float along = oc.dot(d);
    if (along + radius < tnear || along - radius > std::min(tfar, best)) continue;
    if ((oc - along * d).squaredNorm() > radius * radius) continue;
    // Slab test in the box frame (z up, x along the heading).
    const float cs = static_cast<float>(std::cos(b.yaw)), sn = static_cast<float>(std::sin(b.yaw));
    const Eigen::Vector3f q = o - b.base.cast<float>();
    const Eigen::Vector3f lo(cs * q.x() + sn * q.y(), -sn * q.x() + cs * q.y(), q.z());
    const Eigen::Vector3f ld(cs * d.x() + sn * d.y(), -sn * d.x() + cs * d.y(), d.z());
    const Eigen::Vector3f mn(static_cast<float>(-b.half_length), static_cast<float>(-b.half_width), 0.0f);
    const Eigen::Vector3f mx(static_cast<float>(b.half_length), static_cast<float>(b.half_width), static_cast<float>(b.height));
    float t0 = tnear, t1 = std::min(tfar, best);
    int axis = -1;
    bool miss = false;
    for (int k = 0; k < 3 && !miss; ++k) {
      if (std::abs(ld[k]) < 1e-9f) {
        miss = lo[k] < mn[k] || lo[k] > mx[k];
        continue;
      }
      float a = (mn[k] - lo[k]) / ld[k], e = (mx[k] - lo[k]) / ld[k];
      if (a > e) std::swap(a, e);
      if (a > t0) t0 = a, axis = k;
      t1 = std::min(t1, e);
      miss = t0 > t1;
    }
    if (miss || axis < 0) continue;  // no hit, or the ray starts inside the box
    best = t0;
    if (cos_incidence) *cos_incidence = std::abs(ld[axis]);
    if (material) *material = b.material;
  }
  return best;
}

}  // namespace wiln::sim

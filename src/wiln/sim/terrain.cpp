// Bare-earth terrain: a valley holding the path network, hills beyond it (§4.3, Fig. 8: "the path network
// is located in a valley, surrounded by various mountains"), trails graded to ≤ max_trail_slope, a river
// channel, and a steeper hillside behind the cabin (§5.3, Fig. 16).
#include <algorithm>
#include <cmath>

#include "wiln/sim/noise.hpp"
#include "wiln/sim/rng.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {
namespace {

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Natural (ungraded) ground height.
struct Natural {
  const WorldConfig& c;
  std::uint64_t seed;
  std::vector<Eigen::Vector2d> axis;  // decimated path points: the valley floor
  Eigen::Vector2d cabin;

  double axis_distance(const Eigen::Vector2d& p) const {
    double d2 = 1e18;
    for (const auto& q : axis) d2 = std::min(d2, (p - q).squaredNorm());
    return std::sqrt(d2);
  }
  double operator()(const Eigen::Vector2d& p, double dist_axis) const {
    double h = 0.015 * p.x();                                          // the valley rises gently to the cabin
    h += c.valley_depth * std::pow(std::min(dist_axis, 600.0) / 400.0, 2);  // valley walls
    h += c.relief * fractal_noise(seed, p.x(), p.y(), 220.0, 4);      // hills and hollows
    // The cabin sits at the foot of a slope rising to the north-east.
    const Eigen::Vector2d d = p - cabin;
    const double up = d.dot(Eigen::Vector2d(0.6, 0.8));
    h += 0.18 * std::max(0.0, up) * (1 - smoothstep(60, 120, d.norm()));
    return h;
  }
};

}  // namespace

Grid river_distance(const Grid& g, const River& r, double reach) {
  Grid d(g.origin(), g.resolution(), g.nx(), g.ny(), static_cast<float>(reach));
  for (size_t k = 0; k + 1 < r.points.size(); ++k) {
    const Eigen::Vector2d a = r.points[k], seg = r.points[k + 1] - a;
    const Eigen::Vector2d lo = a.cwiseMin(r.points[k + 1]).array() - reach, hi = a.cwiseMax(r.points[k + 1]).array() + reach;
    const int i0 = std::max(0, static_cast<int>(std::floor((lo.x() - g.origin().x()) / g.resolution())));
    const int j0 = std::max(0, static_cast<int>(std::floor((lo.y() - g.origin().y()) / g.resolution())));
    const int i1 = std::min(g.nx() - 1, static_cast<int>(std::ceil((hi.x() - g.origin().x()) / g.resolution())));
    const int j1 = std::min(g.ny() - 1, static_cast<int>(std::ceil((hi.y() - g.origin().y()) / g.resolution())));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d p = g.node(i, j);
        const double t = std::clamp((p - a).dot(seg) / seg.squaredNorm(), 0.0, 1.0);
        d.at(i, j) = std::min(d.at(i, j), static_cast<float>((a + t * seg - p).norm()));
      }
  }
  return d;
}

Grid generate_terrain(const WorldConfig& c, std::uint64_t seed, const PathNetwork& net) {
  const Eigen::Vector2d lo = net.bbox_min.array() - c.margin, hi = net.bbox_max.array() + c.margin;
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / c.resolution)) + 1;
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / c.resolution)) + 1;
  Grid g(lo, c.resolution, nx, ny);

  Natural nat{c, Rng::mix(seed ^ stream::kTerrain), {}, net.place("cabin").position};
  for (const Path* p : net.all())
    for (size_t i = 0; i < p->points.size(); i += 20) nat.axis.push_back(p->points[i]);

  // Graded profile of each path: natural height along it, smoothed over ±25 m, then slope-limited so that
  // trails stay drivable (≤ max_trail_slope, issue 5: "slopes up to ≈ 15 %").
  std::vector<std::vector<double>> profiles;
  for (const Path* p : net.all()) {
    std::vector<double> raw(p->points.size());
    for (size_t i = 0; i < raw.size(); ++i) raw[i] = nat(p->points[i], 0.0);
    std::vector<double> sm(raw.size());
    for (size_t i = 0; i < raw.size(); ++i) {
      const size_t a = i > 25 ? i - 25 : 0, b = std::min(raw.size() - 1, i + 25);
      double sum = 0;
      for (size_t k = a; k <= b; ++k) sum += raw[k];
      sm[i] = sum / static_cast<double>(b - a + 1);
    }
    for (int pass = 0; pass < 2; ++pass) {  // forward and backward slope limiting
      for (size_t i = 1; i < sm.size(); ++i) {
        const double ds = p->s[i] - p->s[i - 1], lim = c.max_trail_slope * 0.9 * ds;
        sm[i] = std::clamp(sm[i], sm[i - 1] - lim, sm[i - 1] + lim);
      }
      for (size_t i = sm.size() - 1; i-- > 0;) {
        const double ds = p->s[i + 1] - p->s[i], lim = c.max_trail_slope * 0.9 * ds;
        sm[i] = std::clamp(sm[i], sm[i + 1] - lim, sm[i + 1] + lim);
      }
    }
    profiles.push_back(std::move(sm));
  }
  const auto paths = net.all();
  auto profile_at = [&](const Path* path, double arc) {
    size_t k = 0;
    while (paths[k] != path) ++k;
    const auto& pr = profiles[k];
    const size_t i = std::min(static_cast<size_t>(std::max(0.0, std::round(arc))), pr.size() - 1);
    return pr[i];  // paths are sampled every ≈ 1 m, so index ≈ arc
  };

  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const Eigen::Vector2d p = g.node(i, j);
      const auto cor = net.corridor(p);
      const double da = cor.centre_distance < 1e8 ? cor.centre_distance : nat.axis_distance(p);
      double h = nat(p, std::min(da, nat.axis_distance(p)));
      if (cor.path) {
        // Flat across the trail, blending into the natural slope over 12 m beyond its edge.
        const double w = 1 - smoothstep(0.0, 12.0, cor.edge_distance);
        h = w * profile_at(cor.path, cor.arc) + (1 - w) * h;
      }
      g.at(i, j) = static_cast<float>(h);
    }

  // River channel: banks drop to the water over 3 m. Carved after grading, so the bridge spans a real gap.
  const River& r = net.river;
  const Grid dist = river_distance(g, r, r.width / 2 + 3.5);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double cut = (r.depth + 0.8) * (1 - smoothstep(r.width / 2, r.width / 2 + 3.0, dist.at(i, j)));
      g.at(i, j) -= static_cast<float>(cut);
    }
  return g;
}

}  // namespace wiln::sim

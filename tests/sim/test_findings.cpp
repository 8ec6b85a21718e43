// The report's qualitative findings must appear in the simulator (issue 5):
//  - §5.2 / §6.1: on path A's trail corridors registration is less constrained along the direction of travel
//    than on path C's forest road, measured with the report's own perturbation metric, computed here with a
//    small point-to-plane error (sim must not depend on wiln's registration code).
// (The smallest eigenvalue of Σ n nᵀ does NOT show the effect in the simulator: docs/sim.md, "Findings".)
//  - §5.3 / Fig. 15–16: after snow accumulation the scan overlap with the teach-time map (points within
//    0.5 m) drops far more near the cabin, where the drift changes the terrain's steepness, than in the woods
//    (drooping loaded branches) or at the garage, which drops once a truck is parked (R14).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <unordered_map>

#include "shared_world.hpp"
#include "wiln/sim/lidar.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/sim/weather.hpp"

namespace wiln::sim {
namespace {

struct KeyHash {
  size_t operator()(const Eigen::Vector3i& k) const {
    return static_cast<size_t>(k.x()) * 73856093u ^ static_cast<size_t>(k.y()) * 19349663u ^ static_cast<size_t>(k.z()) * 83492791u;
  }
};
using VoxelMap = std::unordered_map<Eigen::Vector3i, std::vector<Eigen::Vector3d>, KeyHash>;

Eigen::Vector3i key(const Eigen::Vector3d& p, double cell) {
  return (p / cell).array().floor().cast<int>();
}

// §5.2's metric: a scan registered to a map built from nearby poses, perturbed along the direction of travel
// by −6..6 m; the standard deviation of the (truncated) point-to-plane error over the perturbations. A flat
// error function (low σ) means weak longitudinal constraint.
double perturbation_sd(const World& w, const Scene& scene, const Path& path, double s) {
  Lidar lidar(LidarConfig{}, 1, Eigen::Matrix<double, 6, 1>((Eigen::Matrix<double, 6, 1>() << -1.065, -0.76, 0, 1.065, 0.76, 0.85).finished()));
  auto pose_at = [&](double a) {
    const Eigen::Vector2d q = path.at(a);
    return Isometry3(from_xyz_rpy(q.x(), q.y(), w.ground_height(q), 0, 0, path.heading_at(a)));
  };
  auto world_points = [&](double a, double cell) {
    const Isometry3 T = pose_at(a) * lidar.extrinsic();
    const PointCloud c = lidar.sweep(scene, 0, [&](double) { return pose_at(a); });
    VoxelMap sub;
    std::vector<Eigen::Vector3d> out;
    for (PointCloud::Index i = 0; i < c.size(); ++i) {
      if (c.point(i).norm() > 40) continue;
      const Eigen::Vector3d p = T * c.point(i).cast<double>();
      auto& v = sub[key(p, cell)];
      if (v.empty()) v.push_back(p), out.push_back(p);
    }
    return out;
  };
  // Map: teach sweeps every 3 m around s; normals by PCA in 0.6 m.
  std::vector<Eigen::Vector3d> map;
  for (double a = s - 8; a <= s + 8; a += 4) {
    const auto p = world_points(a, 0.2);
    map.insert(map.end(), p.begin(), p.end());
  }
  const double r = 0.6;
  VoxelMap grid;
  for (const auto& p : map) grid[key(p, r)].push_back(p);
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> mp;  // point, normal
  for (const auto& p : map) {
    const Eigen::Vector3i k = key(p, r);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    int n = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          auto it = grid.find(k + Eigen::Vector3i(dx, dy, dz));
          if (it == grid.end()) continue;
          for (const auto& q : it->second)
            if ((q - p).squaredNorm() < r * r) mean += q, cov += q * q.transpose(), ++n;
        }
    if (n < 5) continue;
    mean /= n;
    cov = cov / n - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    mp.emplace_back(p, es.eigenvectors().col(0));
  }
  const double cell = 1.0;
  std::unordered_map<Eigen::Vector3i, std::vector<int>, KeyHash> nn;
  for (int i = 0; i < static_cast<int>(mp.size()); ++i) nn[key(mp[i].first, cell)].push_back(i);
  // Scan from a repeat pose 1.5 m further on, downsampled to 0.5 m.
  const auto scan = world_points(s + 1.5, 0.8);
  const Eigen::Vector2d h(std::cos(path.heading_at(s + 1.5)), std::sin(path.heading_at(s + 1.5)));
  std::vector<double> errs;
  for (double d = -6; d <= 6 + 1e-9; d += 0.5) {
    const Eigen::Vector3d off(d * h.x(), d * h.y(), 0);
    double sum = 0;
    for (const auto& p0 : scan) {
      const Eigen::Vector3d p = p0 + off;
      const Eigen::Vector3i k = key(p, cell);
      double best = 4.0;  // d_max = 2 m (Table 1), squared
      int bi = -1;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            auto it = nn.find(k + Eigen::Vector3i(dx, dy, dz));
            if (it == nn.end()) continue;
            for (int i : it->second) {
              const double d2 = (mp[i].first - p).squaredNorm();
              if (d2 < best) best = d2, bi = i;
            }
          }
      sum += bi < 0 ? 2.0 : std::min(2.0, std::abs(mp[bi].second.dot(p - mp[bi].first)));
    }
    errs.push_back(sum / static_cast<double>(scan.size()));
  }
  double m = 0, m2 = 0;
  for (double e : errs) m += e, m2 += e * e;
  m /= static_cast<double>(errs.size());
  return std::sqrt(m2 / static_cast<double>(errs.size()) - m * m);
}

TEST(SimFindings, PerturbationErrorIsFlatterInTrailCorridors) {
  const World& w = shared_world();
  const Scene scene(w);
  EXPECT_GT(scene.triangle_count(), 1000000u);
  const Eigen::Vector2d g = w.paths.place("garage").position;
  const auto z = static_cast<float>(w.ground_height(g));
  EXPECT_NEAR(scene.cast(Eigen::Vector3f(g.x(), g.y(), z + 5), Eigen::Vector3f(0, 0, -1), 100), 5.0f, 0.01f);
  double trail = 0, road = 0;
  const int n = 3;
  for (int k = 0; k < n; ++k) {
    const double t = perturbation_sd(w, scene, w.paths.a, w.paths.shared_length + 80 + k * 240.0);
    const double r = perturbation_sd(w, scene, w.paths.c, 75 + k * 50.0);
    std::printf("  pose %d: trail %.4f road %.4f\n", k, t, r);
    trail += t / n;
    road += r / n;
  }
  std::printf("perturbation sd: trail %.4f, road %.4f\n", trail, road);
  RecordProperty("trail_sd", std::to_string(trail));
  RecordProperty("road_sd", std::to_string(road));
  EXPECT_LT(trail, 0.85 * road);
}

// Fraction of a sweep at arc `s` + 1 of path B in world `after` lying within 0.5 m of the teach map, like the
// report's §5.3 overlap. The map is nine teach sweeps every 2 m over s ± 8 in world `before`: dense, as the
// report's map built from the whole teach run is, so that a scan overlaps its own world at ≈ 0.99 everywhere
// (with three sweeps the open garage yard overlapped itself at only 0.91: sampling, not change).
double overlap(const World& before, const Scene& s0, const World& after, const Scene& s1, double s) {
  Lidar lidar(LidarConfig{}, 1, Eigen::Matrix<double, 6, 1>((Eigen::Matrix<double, 6, 1>() << -1.065, -0.76, 0, 1.065, 0.76, 0.85).finished()));
  const Path& b = before.paths.b;
  auto points = [&](const World& w, const Scene& sc, double a) {
    const Eigen::Vector2d q = b.at(a);
    const Isometry3 base = from_xyz_rpy(q.x(), q.y(), w.ground_height(q), 0, 0, b.heading_at(a));
    const PointCloud c = lidar.sweep(sc, 0, [&](double) { return base; });
    std::vector<Eigen::Vector3d> out;
    for (PointCloud::Index i = 0; i < c.size(); ++i)
      if (c.point(i).norm() < 40) out.push_back(base * lidar.extrinsic() * c.point(i).cast<double>());
    return out;
  };
  VoxelMap map;
  for (double d = -8; d <= 8; d += 2)
    for (const auto& p : points(before, s0, s + d)) map[key(p, 0.5)].push_back(p);
  const auto scan = points(after, s1, s + 1.0);
  int hit = 0;
  for (const auto& p : scan) {
    const Eigen::Vector3i k = key(p, 0.5);
    bool found = false;
    for (int dz = -1; dz <= 1 && !found; ++dz)
      for (int dy = -1; dy <= 1 && !found; ++dy)
        for (int dx = -1; dx <= 1 && !found; ++dx) {
          auto it = map.find(k + Eigen::Vector3i(dx, dy, dz));
          if (it == map.end()) continue;
          for (const auto& q : it->second)
            if ((q - p).squaredNorm() < 0.25) {
              found = true;
              break;
            }
        }
    hit += found;
  }
  return static_cast<double>(hit) / static_cast<double>(std::max<size_t>(1, scan.size()));
}

// §5.3, Fig. 15: after snowfall (run R9) the overlap drops most near the cabin (the drift changes the slope)
// and, less, in the woods (loaded branches droop: weather.branch_droop_deg), while the garage, whose walls do
// not move, hardly changes; the garage drops later, when the plow has built banks and a truck is parked (R14).
TEST(SimFindings, AccumulationCutsOverlapMostNearTheCabin) {
  const World& before = shared_world();
  const double days = 4.0;
  WeatherConfig r9;
  r9.site_changes = false;  // snow only: right after the snowfall
  World after = before, later = before;
  apply_accumulation(after, days, r9);
  apply_accumulation(later, days, WeatherConfig{});  // plus the truck and moved blocks (R14, §6.5)
  const Scene s0(before), s1(after), s2(later);
  const double L = before.paths.b.length(), shared = before.paths.shared_length;
  struct Area {
    double teach = 0, after = 0;
  };
  auto area = [&](const char* name, const std::vector<double>& arcs, const World& w, const Scene& sc) {
    Area r;
    for (double a : arcs) {
      const double t = overlap(before, s0, before, s0, a), o = overlap(before, s0, w, sc, a);
      std::printf("  %s arc %.0f: teach %.3f, after %.0f days %.3f\n", name, a, t, days, o);
      r.teach += t / static_cast<double>(arcs.size());
      r.after += o / static_cast<double>(arcs.size());
    }
    std::printf("%s: teach %.3f, after %.3f\n", name, r.teach, r.after);
    RecordProperty(std::string(name) + "_overlap", std::to_string(r.after));
    return r;
  };
  const std::vector<double> garage_arcs = {5, 15, 25};
  const Area garage = area("garage", garage_arcs, after, s1);
  const Area woods = area("woods", {shared + 100, shared + 175, shared + 250, shared + 325}, after, s1);
  const Area cabin = area("cabin", {L - 15, L - 35}, after, s1);
  const Area garage_r14 = area("garage_with_truck", garage_arcs, later, s2);
  // A scan overlaps its own world almost fully (noise, 1 m from the map's poses).
  EXPECT_GT(garage.teach, 0.97);
  EXPECT_GT(woods.teach, 0.97);
  EXPECT_GT(cabin.teach, 0.97);
  // The cabin's drift changes the scene most (R9's failed initialisations), far beyond the other areas.
  EXPECT_LT(cabin.after, woods.after - 0.15);
  EXPECT_LT(cabin.after, garage.after - 0.15);
  // The woods change: branch droop under snow load. Without it (droop 0) the woods dropped by 0.002 only
  // (measured, docs/sim.md); with the default load they drop by ≈ 0.035.
  EXPECT_GT(woods.teach - woods.after, 0.02);
  // The truck and moved blocks cut the garage's overlap further (R14 lowest in the garage, Fig. 15).
  EXPECT_LT(garage_r14.after, garage.after - 0.03);
  // Least among buildings: right after the snowfall the garage, whose walls and blocks do not move and whose
  // yard the plow has not yet cleared, hardly changes; the woods drop well below it. Measured (seed 7):
  // garage 0.986 (poses 0.985–0.987), woods 0.956 (0.948–0.960): a margin twice the asserted one, beyond the
  // pose-to-pose scatter.
  EXPECT_LT(woods.after, garage.after - 0.015);
  EXPECT_GT(woods.teach - woods.after, 2 * (garage.teach - garage.after));
}

}  // namespace
}  // namespace wiln::sim

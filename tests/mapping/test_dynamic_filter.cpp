// Dynamic-point filter (report §3.3 post filter 2; ALGORITHMS.md §4): the probability update, the angular index
// against brute force (azimuth wrap-around included), the block culling against a per-point implementation,
// and scenes: a static yard keeps its points, a box that leaves is removed, falling snow is removed once
// later beams pass through it, points beyond the sensor range are untouched.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <set>

#include "synthetic_scans.hpp"
#include "test_support.hpp"
#include "wiln/mapping/dynamic_filter.hpp"
#include "wiln/mapping/mapper.hpp"

using namespace wiln;
using namespace wiln::mapping;

namespace {

MappingConfig dyn_config() {
  MappingConfig c;
  c.reference.background = false;
  c.input_filters.clear();
  return c;
}

struct PointKey {
  std::uint32_t b[3];
  bool operator<(const PointKey& o) const { return std::memcmp(b, o.b, sizeof b) < 0; }
};
PointKey key_of(const Eigen::Vector3f& p) {
  PointKey k;
  std::memcpy(k.b, p.data(), sizeof k.b);
  return k;
}

std::map<PointKey, MapPoint> snapshot(LocalMap& map) {
  std::map<PointKey, MapPoint> s;
  map.for_each_cell([&](Cell& c) {
    for (const std::uint32_t bi : c.occupied)
      for (const MapPoint& p : c.blocks[bi]->points) s[key_of(p.position)] = p;
  });
  return s;
}

// Map points within `margin` of box b and above the ground (the part of the map the box produced; the ground it
// hid is mapped once it leaves).
std::int64_t points_in_box(const PointCloud& m, const test::Box& b, double margin) {
  std::int64_t n = 0;
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    const Eigen::Vector3d p = m.point(i).cast<double>();
    if ((p.array() >= b.min.array() - margin).all() && (p.array() <= b.max.array() + margin).all() && p.z() > 0.1) ++n;
  }
  return n;
}

}  // namespace

TEST(FastAtan2, WithinFourTenthsOfAMicroradian) {
  WILN_SEEDED_RNG();
  std::normal_distribution<float> n(0, 1);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const float y = n(rng) * (i % 7 ? 1.0f : 1e-3f), x = n(rng);
    worst = std::max(worst, std::abs(static_cast<double>(fast_atan2(y, x)) - std::atan2(static_cast<double>(y), static_cast<double>(x))));
  }
  EXPECT_LT(worst, 4e-7);  // measured worst over 2·10⁸ samples: 3.14e-7 (see fast_atan2)
  EXPECT_EQ(fast_atan2(0, 0), 0.0f);
  EXPECT_NEAR(fast_atan2(0, -1), M_PI, 1e-6);
  EXPECT_NEAR(fast_atan2(-1e-30f, -1), -M_PI, 1e-6);
}

TEST(DynamicProbability, FollowsAlgorithmsSection4) {
  DynamicFilterOptions o;
  const Eigen::Vector3f n = -Eigen::Vector3f::UnitX();  // facing the sensor at the origin
  const Eigen::Vector3f m(10, 0, 0);
  // A beam through m hitting a wall 5 m behind it: strong evidence of a dynamic point.
  auto p = update_probability_dynamic(0.6f, m, n, Eigen::Vector3f(15, 0, 0), 0.0f, o);
  ASSERT_TRUE(p);
  EXPECT_GT(*p, 0.9f);
  // Hand computation: w_v = w_d1 = 1 (up to ε), w_d2 = 1, w_p2 = ε.
  {
    const float eps = 1e-4f, w = eps + (1 - eps) * 1.0f;
    const float c2 = w * w, c1 = 1 - c2, q = 0.6f;
    const float pd = c1 * q + c2 * 1.0f * (0.2f * (1 - q) + 0.99f * q);
    const float ps = c1 * (1 - q) + c2 * eps * (0.8f * (1 - q) + 0.01f * q);
    EXPECT_NEAR(*p, pd / (pd + ps), 1e-6);
  }
  // A hit at the point (δ < ε_D): static evidence.
  p = update_probability_dynamic(0.6f, m, n, Eigen::Vector3f(10.005f, 0, 0), 0.0f, o);
  ASSERT_TRUE(p);
  EXPECT_LT(*p, 0.5f);
  // A hit well in front of the map point: the point may be occluded → no update.
  EXPECT_FALSE(update_probability_dynamic(0.6f, m, n, Eigen::Vector3f(5, 0, 0), 0.0f, o));
  // Grazing view (normal ⟂ ray): almost no change.
  p = update_probability_dynamic(0.6f, m, Eigen::Vector3f::UnitY(), Eigen::Vector3f(15, 0, 0), 0.0f, o);
  ASSERT_TRUE(p);
  EXPECT_NEAR(*p, 0.6f, 1e-3);
  // At the edge of the beam cone (angular distance 2β_h) the evidence vanishes.
  p = update_probability_dynamic(0.6f, m, n, Eigen::Vector3f(15, 0, 0), 4 * 0.01f * 0.01f, o);
  EXPECT_NEAR(*p, 0.6f, 1e-3);
  // Above the threshold the point stays dynamic.
  p = update_probability_dynamic(0.85f, m, n, Eigen::Vector3f(10.005f, 0, 0), 0.0f, o);
  EXPECT_NEAR(*p, 1 - 1e-4, 1e-6);
}

TEST(AngularIndex, NearestMatchesBruteForceAcrossTheWrap) {
  WILN_SEEDED_RNG();
  std::uniform_real_distribution<float> az(-static_cast<float>(M_PI), static_cast<float>(M_PI)), el(-0.45f, 0.3f),
      r(1, 60), u(-0.03f, 0.03f);
  Eigen::Matrix3Xf pts(3, 20000);
  for (Eigen::Index i = 0; i < pts.cols(); ++i) {
    // A quarter near the ±π seam.
    const float a = i % 4 == 0 ? static_cast<float>(M_PI) - std::abs(u(rng)) * (i % 8 == 0 ? 1.0f : -1.0f) : az(rng);
    const float e = el(rng), d = r(rng);
    pts.col(i) = d * Eigen::Vector3f(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  }
  AngularIndex index;
  index.build(pts, 0.005f, 0.01f, 0.01f);
  const float max_sq = 0.02f * 0.02f;
  // The same float arithmetic as the index (an azimuth difference across the seam loses ~5e-7 rad either way).
  auto wrap = [](float a) {
    constexpr float pi = 3.14159265358979f, two_pi = 6.28318530717959f;
    return a > pi ? a - two_pi : (a < -pi ? a + two_pi : a);
  };
  for (int q = 0; q < 5000; ++q) {
    const float phi = el(rng) + u(rng), theta = q % 3 == 0 ? (q % 2 ? 1 : -1) * (static_cast<float>(M_PI) - std::abs(u(rng))) : az(rng);
    float best = max_sq;
    int bi = -1;
    for (int i = 0; i < static_cast<int>(index.size()); ++i) {
      const auto& e = index.entry(i);
      const float dp = phi - e.phi, dt = static_cast<float>(wrap(theta - e.theta));
      const float d = dp * dp + dt * dt;
      if (d < best || (d == best && bi >= 0 && i < bi) || (d <= best && bi < 0)) {
        if (d < best || bi < 0 || i < bi) bi = i;
        best = d;
      }
    }
    float sq = -1;
    const int got = index.nearest(phi, theta, max_sq, sq);
    ASSERT_EQ(got, bi) << "query " << phi << ", " << theta;
    if (got >= 0) {
      ASSERT_NEAR(sq, best, 1e-6f * best + 1e-11f);
    }
  }
  // max_reach bounds every point inside the window.
  for (int q = 0; q < 2000; ++q) {
    const float p0 = el(rng), t0 = az(rng), w = std::abs(u(rng)) * 10, h = std::abs(u(rng)) * 5;
    const float reach = index.max_reach(p0, p0 + h, t0, t0 + w);
    for (int i = 0; i < static_cast<int>(index.size()); ++i) {
      const auto& e = index.entry(i);
      const float dt = static_cast<float>(wrap(e.theta - t0));
      if (e.phi >= p0 && e.phi <= p0 + h && dt >= 0 && dt <= w) {
        ASSERT_GE(reach, e.range * 1.01f + 0.01f - 1e-4f);
      }
    }
  }
}

// The culled, indexed filter gives exactly the per-point rule evaluated against every scan point.
TEST(DynamicFilter, CullingIsExact) {
  WILN_SEEDED_RNG();
  MappingConfig cfg = dyn_config();
  cfg.dynamic_filter.enabled = false;  // build the map without it
  Mapper mapper(cfg, std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  test::Scene scene = test::yard_scene();
  test::ScanOptions so;
  so.azimuth_step_deg = 0.4;
  for (int k = 0; k < 6; ++k) {
    const Isometry3 T = test::pose_xyz_yaw(-6.0 + 2.0 * k, 1.0, 1.2, 0.2 * k);
    mapper.update(test::scan_scene(scene, T, rng, so), T);
  }
  LocalMap& map = mapper.local_map_for_testing();
  const auto before = snapshot(map);
  scene.boxes.erase(scene.boxes.begin() + 4);  // something changed
  const Isometry3 T = test::pose_xyz_yaw(2.0, -1.0, 1.2, 0.7);
  const PointCloud scan = test::scan_scene(scene, T, rng, so);
  DynamicPointFilter filter(cfg.dynamic_filter, cfg.sensor_range, cfg.min_distance_new_point,
                            cfg.surface_normals.max_distance);
  std::vector<Eigen::Vector3f> removed;
  const auto st = filter.apply(map, scan.points(), T, removed);
  EXPECT_GT(st.blocks_culled, 0);
  EXPECT_GT(st.points_updated, 1000);
  const auto after = snapshot(map);
  ASSERT_EQ(after.size(), before.size());
  const AngularIndex& index = filter.index();
  const Eigen::Matrix3f Rt = T.linear().transpose().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const float max_sq = 4 * 0.01f * 0.01f;
  std::int64_t checked = 0;
  for (const auto& [k, mp] : before) {
    const Eigen::Vector3f m = Rt * (mp.position - t);
    float expect = mp.probability_dynamic;
    if (m.norm() < cfg.sensor_range) {
      const Eigen::Vector2f a = spherical_angles(m);
      float best = max_sq;
      int bi = -1;
      for (int i = 0; i < static_cast<int>(index.size()); ++i) {
        const auto& e = index.entry(i);
        float dt = a.y() - e.theta;
        if (dt > static_cast<float>(M_PI)) dt -= 2 * static_cast<float>(M_PI);
        if (dt < -static_cast<float>(M_PI)) dt += 2 * static_cast<float>(M_PI);
        const float d = (a.x() - e.phi) * (a.x() - e.phi) + dt * dt;
        if (d < best || (d == best && (bi < 0 || i < bi))) {
          bi = i;
          best = d;
        }
      }
      if (bi >= 0) {
        const auto p = filter.update_point(mp, m, Rt, index.entry(bi).point, best);
        if (p) expect = *p;
      }
    }
    ASSERT_EQ(after.at(k).probability_dynamic, expect) << "point " << mp.position.transpose();
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<std::int64_t>(before.size()));
  EXPECT_EQ(st.points_removed, static_cast<std::int64_t>(removed.size()));
}

// A robot drives a slow loop through a static yard (2 cm range noise, like the RS-32's). With ε_D matched to that
// noise (0.03 m: the difference of two noisy ranges has σ = 2.8 cm), at least 99 % of the points inserted over 50
// scans stay (measured 99.35–99.43 %); with the ALGORITHMS.md default ε_D = 0.01 (a sensor twice as precise) at
// least 98 % (98.82–98.95 %). With the normals' recompute delay at 8 the filter sees older normals and removes
// more: at least 98.5 % at ε_D = 0.03 (measured 99.00–99.08 %, i.e. ≈ 1.5× the removals).
TEST(DynamicFilter, StaticSceneScannedFiftyTimesKeepsItsPoints) {
  WILN_SEEDED_RNG();
  const std::pair<double, int> cases[] = {{0.03, 0}, {0.01, 0}, {0.03, 8}};
  for (const auto& [eps_d, delay] : cases) {
    MappingConfig cfg = dyn_config();
    cfg.dynamic_filter.eps_d = eps_d;
    cfg.surface_normals.recompute_delay = delay;
    Mapper mapper(cfg, std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
    const test::Scene scene = test::yard_scene();
    std::int64_t inserted = 0, removed = 0;
    for (int k = 0; k < 50; ++k) {
      // A slow loop through the yard (≈ 0.3 m per scan) with turns.
      const double s = 0.3 * k;
      const Isometry3 T = test::pose_xyz_yaw(-7.0 + s, 4.0 * std::sin(0.15 * s), 1.2, 0.4 * std::cos(0.2 * s));
      const auto st = mapper.update(test::scan_scene(scene, T, rng), T);
      inserted += st.inserted;
      removed += st.removed;
    }
    const double kept = 1.0 - static_cast<double>(removed) / static_cast<double>(inserted);
    RecordProperty("kept_ratio_eps_d_" + std::to_string(eps_d) + "_delay_" + std::to_string(delay), std::to_string(kept));
    EXPECT_GE(kept, delay > 0 ? 0.985 : (eps_d >= 0.03 ? 0.99 : 0.98))
        << "ε_D " << eps_d << ", recompute delay " << delay << ": " << removed << " of " << inserted << " removed";
  }
}

// ALGORITHMS.md §4 as written (surface_aware: false) erodes flat ground seen at grazing incidence: recorded here
// so that the difference stays measured (docs/mapping.md).
TEST(DynamicFilter, WrittenRuleErodesGroundBetweenRings) {
  WILN_SEEDED_RNG();
  MappingConfig cfg = dyn_config();
  cfg.dynamic_filter.surface_aware = false;
  cfg.dynamic_filter.eps_d = 0.03;
  Mapper mapper(cfg, std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  const test::Scene scene = test::yard_scene();
  std::int64_t inserted = 0, removed = 0;
  for (int k = 0; k < 50; ++k) {
    const double s = 0.3 * k;
    const Isometry3 T = test::pose_xyz_yaw(-7.0 + s, 4.0 * std::sin(0.15 * s), 1.2, 0.4 * std::cos(0.2 * s));
    const auto st = mapper.update(test::scan_scene(scene, T, rng), T);
    inserted += st.inserted;
    removed += st.removed;
  }
  const double kept = 1.0 - static_cast<double>(removed) / static_cast<double>(inserted);
  RecordProperty("kept_ratio_written_rule", std::to_string(kept));
  EXPECT_LT(kept, 0.9);
}

TEST(DynamicFilter, BoxThatLeavesIsRemoved) {
  WILN_SEEDED_RNG();
  Mapper mapper(dyn_config(), std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  test::Scene scene = test::yard_scene();
  const test::Box car{Eigen::Vector3d(6, -1.5, 0), Eigen::Vector3d(7.6, 2.5, 1.6)};  // a vehicle parked ahead
  scene.boxes.push_back(car);
  auto pose = [](int k) { return test::pose_xyz_yaw(-6.0 + 0.15 * k, 1.0, 1.2, 0.05 * k); };
  for (int k = 0; k < 10; ++k) mapper.update(test::scan_scene(scene, pose(k), rng), pose(k));
  const std::int64_t car_points = points_in_box(mapper.local_map_cloud(), car, 0.05);
  ASSERT_GT(car_points, 300);
  scene.boxes.pop_back();  // it drives away
  int scans_needed = -1;
  for (int k = 10; k < 20; ++k) {
    mapper.update(test::scan_scene(scene, pose(k), rng), pose(k));
    const std::int64_t left = points_in_box(mapper.local_map_cloud(), car, 0.05);
    if (scans_needed < 0 && left <= car_points / 20) scans_needed = k - 9;
  }
  EXPECT_GE(scans_needed, 1);
  EXPECT_LE(scans_needed, 4) << "scans to remove 95 % of the box";
  // The ground under it is mapped again.
  const PointCloud m = mapper.local_map_cloud();
  std::int64_t ground = 0;
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    const Eigen::Vector3f p = m.point(i);
    ground += p.x() > 4.5f && p.x() < 7.5f && p.y() > -2.8f && p.y() < -1.4f && std::abs(p.z()) < 0.1f;
  }
  EXPECT_GT(ground, 50);
}

TEST(DynamicFilter, MovingObjectLeavesNoTrail) {
  WILN_SEEDED_RNG();
  Mapper mapper(dyn_config(), std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  test::Scene scene = test::yard_scene();
  // A pedestrian-sized box walking 0.3 m per scan across the yard in front of a slowly moving robot.
  scene.boxes.push_back({});
  auto on_path = [](const Eigen::Vector3f& p) {
    return p.x() > -10.0f && p.x() < 4.0f && p.y() > 4.9f && p.y() < 5.5f && p.z() > 0.15f;
  };
  std::set<PointKey> walker;  // every walker point that ever entered the map (behind its last positions)
  for (int k = 0; k < 60; ++k) {
    const double x = -10 + 0.3 * k;
    scene.boxes.back() = test::Box{Eigen::Vector3d(x, 5, 0), Eigen::Vector3d(x + 0.5, 5.4, 1.8)};
    const Isometry3 T = test::pose_xyz_yaw(-4.0 + 0.05 * k, -2.0, 1.2, 0.0);
    mapper.update(test::scan_scene(scene, T, rng), T);
    const PointCloud m = mapper.local_map_cloud();
    for (Eigen::Index i = 0; i < m.size(); ++i)
      if (on_path(m.point(i))) walker.insert(key_of(m.point(i)));
  }
  const PointCloud m = mapper.local_map_cloud();
  std::int64_t trail = 0;
  for (Eigen::Index i = 0; i < m.size(); ++i) trail += on_path(m.point(i));
  RecordProperty("walker_points", std::to_string(walker.size()));
  RecordProperty("trail_left", std::to_string(trail));
  ASSERT_GT(walker.size(), 1000u);
  // What may stay: the top edge of the walker, a row of points whose fitted normal is vertical, seen at
  // grazing incidence by the beams that pass over it (w_v ≈ 0.08): at most 2 %.
  EXPECT_LE(trail, static_cast<std::int64_t>(walker.size()) / 50) << "points left along the walker's path";
}

TEST(DynamicFilter, FallingSnowIsRemovedOnceSeenThrough) {
  WILN_SEEDED_RNG();
  Mapper mapper(dyn_config(), std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  const test::Scene scene = test::yard_scene();
  auto pose = [](int k) { return test::pose_xyz_yaw(-3.0 + 0.1 * k, 0.0, 1.2, 0.0); };  // 1 m/s at 10 Hz
  for (int k = 0; k < 5; ++k) mapper.update(test::scan_scene(scene, pose(k), rng), pose(k));
  // Scan 5: 1 % of the beams return from flakes 2–15 m away, in front of the surface they would have hit.
  PointCloud snowy = test::scan_scene(scene, pose(5), rng);
  std::uniform_real_distribution<float> u01(0, 1);
  std::vector<Eigen::Vector3f> flakes_world;
  for (Eigen::Index i = 0; i < snowy.size(); ++i) {
    const float r = snowy.point(i).norm();
    if (u01(rng) > 0.01f || r < 3.0f) continue;
    const float d = 2.0f + u01(rng) * (std::min(15.0f, r - 0.5f) - 2.0f);
    snowy.points().col(i) *= d / r;
    flakes_world.push_back((pose(5) * snowy.point(i).cast<double>()).cast<float>());
  }
  ASSERT_GT(flakes_world.size(), 100u);
  const auto st = mapper.update(snowy, pose(5));
  EXPECT_GE(st.inserted, static_cast<std::int64_t>(flakes_world.size() * 9 / 10));  // flakes are isolated
  // Per flake: −1 when it is not in the map, else whether the map took it for a lone point (isolated: fewer than
  // two other map points within 3ρ, so §4's rule on the point itself) or for a surface (flakes that fell close
  // enough together to fit a plane: the surface-aware rule compares the beam with that plane's crossing, weaker
  // evidence for a plane of random orientation).
  auto flakes_in_map = [&] {
    std::vector<std::pair<Eigen::Vector3f, int>> points;  // (removed points leave the map at commit())
    for (const auto& [key, mp] : snapshot(mapper.local_map_for_testing())) points.emplace_back(mp.position, mp.isolated);
    std::vector<int> state(flakes_world.size(), -1);
    for (std::size_t f = 0; f < flakes_world.size(); ++f)
      for (const auto& [x, isolated] : points)
        if ((x - flakes_world[f]).squaredNorm() < 1e-10f) {
          state[f] = isolated;
          break;
        }
    return state;
  };
  const auto inserted_state = flakes_in_map();
  const std::int64_t inserted_flakes = std::count_if(inserted_state.begin(), inserted_state.end(), [](int v) { return v >= 0; });
  // Brute-force oracle of "seen through": in one of the later scans, the flake's nearest beam in (φ, θ) lies
  // within β_h / 2 of it (w_d1 ≥ 0.75: from the 0.6 prior, one such pass takes p above τ_d) and hit something at
  // least 0.5 m beyond it. A flake no later beam came that close to has had no such evidence yet.
  const double beta_h = dyn_config().dynamic_filter.beam_half_angle;
  std::vector<char> seen_through(flakes_world.size(), 0);
  for (int k = 6; k < 9; ++k) {
    const PointCloud scan = test::scan_scene(scene, pose(k), rng);
    mapper.update(scan, pose(k));
    std::vector<Eigen::Vector2d> angles(static_cast<std::size_t>(scan.size()));
    auto angles_of = [](const Eigen::Vector3d& p) {
      return Eigen::Vector2d(std::atan2(p.z(), std::hypot(p.x(), p.y())), std::atan2(p.y(), p.x()));
    };
    for (Eigen::Index i = 0; i < scan.size(); ++i)
      angles[static_cast<std::size_t>(i)] = angles_of(scan.point(i).cast<double>());
    const Isometry3 inv = pose(k).inverse();
    for (std::size_t f = 0; f < flakes_world.size(); ++f) {
      const Eigen::Vector3d m = inv * flakes_world[f].cast<double>();
      const Eigen::Vector2d a = angles_of(m);
      double best = 1e9;
      Eigen::Index nearest = 0;
      for (Eigen::Index i = 0; i < scan.size(); ++i) {
        double dt = std::abs(angles[static_cast<std::size_t>(i)].y() - a.y());
        dt = std::min(dt, 2 * M_PI - dt);
        const double dp = angles[static_cast<std::size_t>(i)].x() - a.x();
        const double d2 = dp * dp + dt * dt;
        if (d2 < best) best = d2, nearest = i;
      }
      if (best <= 0.25 * beta_h * beta_h && scan.point(nearest).cast<double>().norm() > m.norm() + 0.5)
        seen_through[f] = 1;
    }
  }
  const auto final_state = flakes_in_map();
  std::int64_t left = 0, seen = 0, seen_left_isolated = 0;
  for (std::size_t f = 0; f < flakes_world.size(); ++f) {
    seen += seen_through[f];
    left += final_state[f] >= 0;
    seen_left_isolated += seen_through[f] && final_state[f] == 1;
  }
  RecordProperty("flakes_inserted", std::to_string(inserted_flakes));
  RecordProperty("flakes_left_after_3_scans", std::to_string(left));
  RecordProperty("flakes_seen_through", std::to_string(seen));
  RecordProperty("flakes_seen_through_isolated_left", std::to_string(seen_left_isolated));
  // Measured over 230 fresh seeds (2026-12-20): 94–98 % of the flakes seen through; of the isolated flakes seen
  // through, at most 2 left in a run (15 in 110 000); all flakes left ≤ 5.3 % (median 2.5 %; a 5 % bound
  // failed about 1 run in 200), nearly all of them surface-like clusters, whose removal takes more passes.
  EXPECT_GE(seen, static_cast<std::int64_t>(flakes_world.size()) * 8 / 10) << "later scans saw through too few";
  EXPECT_LE(seen_left_isolated, std::max<std::int64_t>(2, seen / 100)) << "isolated flakes seen through, still in the map";
  EXPECT_LE(left, inserted_flakes / 10) << left << " of " << inserted_flakes << " flakes still in the map";
}

TEST(DynamicFilter, PointsBeyondTheSensorRangeAreUntouched) {
  WILN_SEEDED_RNG();
  MappingConfig cfg = dyn_config();
  cfg.sensor_range = 25.0;
  cfg.reference.radius = 0;
  Mapper mapper(cfg, std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  test::Scene scene = test::yard_scene();
  for (int k = 0; k < 4; ++k) {
    const Isometry3 T = test::pose_xyz_yaw(-15.0 + k, -15.0, 1.2, 0.8);
    mapper.update(test::scan_scene(scene, T, rng), T);
  }
  LocalMap& map = mapper.local_map_for_testing();
  const auto before = snapshot(map);
  const Isometry3 T = test::pose_xyz_yaw(12.0, 12.0, 1.2, 0.8);
  scene.boxes.clear();  // everything the first scans saw is gone…
  DynamicPointFilter filter(cfg.dynamic_filter, cfg.sensor_range);
  std::vector<Eigen::Vector3f> removed;
  filter.apply(map, test::scan_scene(scene, T, rng).points(), T, removed);
  const auto after = snapshot(map);
  std::int64_t far = 0, near_changed = 0;
  for (const auto& [k, mp] : before) {
    const double d = (mp.position.cast<double>() - T.translation()).norm();
    if (d >= cfg.sensor_range) {
      ++far;
      ASSERT_EQ(after.at(k).probability_dynamic, mp.probability_dynamic);
      ASSERT_FALSE(after.at(k).flags & MapPoint::kRemoved);
    } else {
      near_changed += after.at(k).probability_dynamic != mp.probability_dynamic;
    }
  }
  EXPECT_GT(far, 1000);
  EXPECT_GT(near_changed, 100);
}

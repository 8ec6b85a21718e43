// Weather: precipitation returns are near-range and scale with intensity; accumulation raises the ground
// unevenly (open flat ground > dense canopy, roofs raised, banks along plowed garage roads, the cabin's slope
// changes), bends loaded branches down and lays snow lumps on them, deterministically.
#include <gtest/gtest.h>

#include <cmath>

#include "wiln/sim/lidar.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/sim/weather.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {
namespace {

int precipitation_returns(const std::string& kind, double intensity, double* max_range = nullptr) {
  const Scene scene(flat_world(60).meshes());
  LidarConfig lc;
  lc.self_mask = false;
  Eigen::Matrix<double, 6, 1> body;
  body << 0, 0, -100, 0, 0, -100;
  Lidar lidar(lc, 9, body);
  WeatherConfig wc;
  wc.precipitation = kind;
  wc.intensity = intensity;
  const Precipitation p(wc);
  int n = 0;
  for (int k = 0; k < 5; ++k) lidar.sweep(scene, 0.1 * k, [](double) { return Isometry3::Identity(); }, &p);
  n = static_cast<int>(lidar.stats().precipitation);
  if (max_range) *max_range = wc.particle_max_range;
  return n;
}

TEST(SimWeather, PrecipitationReturnsFollowIntensity) {
  EXPECT_EQ(precipitation_returns("clear", 5.0), 0);
  const int light = precipitation_returns("snowfall", 0.5), heavy = precipitation_returns("snowfall", 4.0);
  EXPECT_GT(light, 20);
  EXPECT_NEAR(static_cast<double>(heavy) / light, 8.0, 2.5);  // ∝ intensity
  EXPECT_LT(precipitation_returns("rain", 4.0), heavy);       // raindrops return less than flakes
  // About 0.5 % of the rays at 1.5 mm/h of snowfall.
  const double frac = precipitation_returns("snowfall", 1.5) / (5.0 * 57600);
  EXPECT_GT(frac, 0.002);
  EXPECT_LT(frac, 0.01);
}

TEST(SimWeather, FlakesAreNearRangeAndDim) {
  const Scene scene(flat_world(60).meshes());
  LidarConfig lc;
  lc.self_mask = false;
  lc.extrinsic = "0 0 30 0 0 0";  // high above the ground: rings land far away, flakes stand out
  Eigen::Matrix<double, 6, 1> body;
  body << 0, 0, -100, 0, 0, -100;
  Lidar lidar(lc, 9, body);
  WeatherConfig wc;
  wc.precipitation = "snowfall";
  wc.intensity = 3;
  const Precipitation p(wc);
  const PointCloud c = lidar.sweep(scene, 0, [](double) { return Isometry3::Identity(); }, &p);
  const auto& in = c.descriptor(descriptor::kIntensity);
  int flakes = 0;
  for (PointCloud::Index i = 0; i < c.size(); ++i)
    if (c.point(i).z() > -29.0) {  // not on the ground
      ++flakes;
      EXPECT_LT(c.point(i).norm(), wc.particle_max_range + 1e-3);
      EXPECT_LT(in(0, i), 45.0f);
    }
  EXPECT_GT(flakes, 50);
}

// One test: each CTest test is its own process and the world takes a few seconds to generate.
TEST(SimWeather, AccumulationIsUnevenAndChangesTheGarageArea) {
  WorldConfig wc;
  wc.margin = 40;
  const World before = generate_world(wc, 3);
  World after_world = before;
  apply_accumulation(after_world, 4.0, WeatherConfig{});
  const World* before_ = &before;
  const World* after_ = &after_world;

  double open = 0, covered = 0;
  int no = 0, nc = 0;
  const Eigen::Vector2d cabin = before_->paths.place("cabin").position, garage = before_->paths.place("garage").position;
  for (int j = 0; j < before_->snow.ny(); j += 2)
    for (int i = 0; i < before_->snow.nx(); i += 2) {
      const Eigen::Vector2d p = before_->snow.node(i, j);
      if ((p - cabin).norm() < 60 || (p - garage).norm() < 120) continue;
      if (before_->bare.gradient(p).norm() > 0.05) continue;
      const double add = after_->snow.at(i, j) - before_->snow.at(i, j);
      if (before_->canopy.sample(p) < 0.05) open += add, ++no;
      if (before_->canopy.sample(p) > 0.8) covered += add, ++nc;
    }
  ASSERT_GT(no, 50);
  ASSERT_GT(nc, 50);
  EXPECT_NEAR(open / no, 0.2, 0.05);  // 4 days × 5 cm on open flat ground
  EXPECT_LT(covered / nc, 0.4 * open / no);

  for (size_t k = 0; k < before_->buildings.size(); ++k) {
    const Building& b = before_->buildings[k];
    if (b.name == "garage" || b.name == "cabin") {
      EXPECT_NEAR(after_->buildings[k].roof_snow - b.roof_snow, 0.2, 1e-9);
    }
    if (b.name.rfind("block", 0) == 0) {
      EXPECT_GT((after_->buildings[k].base - b.base).norm(), 0.01) << "blocks moved";
    }
  }
  EXPECT_EQ(after_->buildings.back().name, "truck");
  // The plowed yard stays clear while banks grow at its edge.
  const Eigen::Vector2d g = before_->paths.place("garage").position;
  EXPECT_NEAR(after_->snow.sample(g), before_->snow.sample(g), 1e-6);
  double bank = 0;
  for (int k = 0; k < 36; ++k) {
    const Eigen::Vector2d p = g + 41.5 * Eigen::Vector2d(std::cos(k * M_PI / 18), std::sin(k * M_PI / 18));
    bank = std::max(bank, after_->snow.sample(p) - before_->snow.sample(p));
  }
  EXPECT_GT(bank, 0.4);
  // Near the cabin the drift is uneven: the slope of the ground changes, not just its height.
  const Eigen::Vector2d c = before_->paths.place("cabin").position;
  double max_change = 0;
  for (int k = 0; k < 16; ++k) {
    const Eigen::Vector2d p = c + 20.0 * Eigen::Vector2d(std::cos(k * M_PI / 8), std::sin(k * M_PI / 8));
    max_change = std::max(max_change, (after_->surface.gradient(p) - before_->surface.gradient(p)).norm());
  }
  EXPECT_GT(max_change, 0.02);
  // Snow load on the forest (§5.3 Trails): branches droop (the crown's clumps sink on average, the outer
  // ones most), snow lumps lie on them, trunks and walls do not move.
  ASSERT_EQ(after_->crowns.vertices.size(), before_->crowns.vertices.size());
  double sink = 0, sink_outer = 0;
  int n_outer = 0;
  for (const Tree& t : before_->trees)
    for (std::uint32_t q = t.crown_first; q < t.crown_first + t.crown_count; ++q)
      for (std::uint32_t v : before_->crowns.triangles[q]) {
        const double dz = before_->crowns.vertices[v].z() - after_->crowns.vertices[v].z();
        sink += dz / static_cast<double>(before_->crowns.vertices.size());
        if ((before_->crowns.vertices[v].head<2>().cast<double>() - t.position).norm() > 0.8 * t.crown_radius)
          sink_outer += dz, ++n_outer;
      }
  ASSERT_GT(n_outer, 100);
  std::printf("crown clumps sink %.3f m on average, %.3f m in the outer fifth; %zu snow lumps\n", sink,
              sink_outer / n_outer, after_->crown_snow.size());
  EXPECT_GT(sink, 0.05);
  EXPECT_GT(sink_outer / n_outer, 2 * sink);
  EXPECT_GT(after_->crown_snow.size(), before_->crowns.size() / 5);
  EXPECT_EQ(after_->trunks.vertices, before_->trunks.vertices);
  // Snow alone (run R9): no truck, blocks in place.
  WeatherConfig snow_only;
  snow_only.site_changes = false;
  World r9(*before_);
  apply_accumulation(r9, 4.0, snow_only);
  EXPECT_EQ(r9.buildings.size(), before_->buildings.size());
  for (size_t k = 0; k < before_->buildings.size(); ++k) EXPECT_EQ(r9.buildings[k].base, before_->buildings[k].base);
  // ... and the plow has not come yet: fresh snow on the yard (open ground: 4 days × 5 cm × 0.6–1.4 drift), no bank.
  const double yard = r9.snow.sample(g) - before_->snow.sample(g);
  EXPECT_GT(yard, 0.1);
  EXPECT_LT(yard, 0.3);
  double r9_bank = 0;
  for (int k = 0; k < 36; ++k) {
    const Eigen::Vector2d p = g + 41.5 * Eigen::Vector2d(std::cos(k * M_PI / 18), std::sin(k * M_PI / 18));
    r9_bank = std::max(r9_bank, r9.snow.sample(p) - before_->snow.sample(p));
  }
  EXPECT_LT(r9_bank, 0.3);
  // Deterministic.
  World again(*before_);
  apply_accumulation(again, 4.0, WeatherConfig{});
  EXPECT_EQ(again.hash(), after_->hash());
  EXPECT_NE(before_->hash(), after_->hash());
}

}  // namespace
}  // namespace wiln::sim

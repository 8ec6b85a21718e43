// World generation: determinism (same seed → bit-identical), the report's path network (§4.3), and the
// layers the other tests rely on.
#include <gtest/gtest.h>

#include <chrono>

#include "wiln/sim/world.hpp"
#include "shared_world.hpp"

namespace wiln::sim {
namespace {


void check_path_network(const World& w) {
  EXPECT_NEAR(w.paths.a.length(), 1400, 30);  // §4.3: A ≈ 1.4 km
  EXPECT_NEAR(w.paths.b.length(), 1500, 30);  // B ≈ 1.5 km
  EXPECT_NEAR(w.paths.drive_path("C").length(), 500, 30);  // C ≈ 0.5 km round trip
  // B follows A for its first third.
  for (double s = 0; s < w.paths.shared_length - 5; s += 10)
    EXPECT_LT((w.paths.a.at(s) - w.paths.b.at(s)).norm(), 1.0) << s;
  EXPECT_GT((w.paths.a.at(w.paths.a.length() * 0.6) - w.paths.b.at(w.paths.a.length() * 0.6)).norm(), 20.0);
  // Widths: ski trail ≥ 4.5 m, road ≥ 9.1 m except the narrow stretch before the gazebo.
  for (double wd : w.paths.a.widths) EXPECT_GE(wd, 4.5);
  int road = 0;
  for (size_t i = 0; i < w.paths.c.widths.size(); ++i)
    if (w.paths.c.kinds[i] == PathKind::Road) {
      EXPECT_GE(w.paths.c.widths[i], 9.1);
      ++road;
    }
  EXPECT_GT(road, 150);
  // Both A and B end at the cabin, C at the gazebo.
  EXPECT_LT((w.paths.a.points.back() - w.paths.place("cabin").position).norm(), 1.0);
  EXPECT_LT((w.paths.b.points.back() - w.paths.place("cabin").position).norm(), 1.0);
  EXPECT_GT(w.paths.swamp_end - w.paths.swamp_begin, 50);
  // Curvature within the report's range (Fig. 17 bins go up to ≥ 0.13 1/m), with real curves in it.
  double kmax = 0;
  for (double s = 5; s + 5 < w.paths.b.length(); s += 1) kmax = std::max(kmax, std::abs(w.paths.b.curvature_at(s)));
  EXPECT_GT(kmax, 0.04);
  EXPECT_LT(kmax, 0.2);
}

void check_trails_drivable(const World& w) {
  for (const Path* p : w.paths.all()) {
    double worst = 0;
    for (double s = 5; s + 5 < p->length(); s += 5) {
      const double dz = w.ground_height(p->at(s + 2.5)) - w.ground_height(p->at(s - 2.5));
      worst = std::max(worst, std::abs(dz) / 5.0);
    }
    EXPECT_LT(worst, 0.2) << p->name;  // issue 5: slopes up to ≈ 15 % (plus snow-depth variation)
    // Nothing on the centreline: no tree, building or river blocks the path.
    for (double s = 0; s < p->length(); s += 2) {
      const Eigen::Vector2d q = p->at(s);
      const auto hit = w.collision(Rect2{q, 0.3, 0.3, p->heading_at(s)});
      EXPECT_FALSE(hit.has_value()) << p->name << " at s=" << s << ": " << hit.value_or("");
    }
  }
}

void check_forest_and_snow(const World& w) {
  EXPECT_GT(w.trees.size(), 5000u);
  EXPECT_GT(w.crowns.size(), 100000u);
  // Less snow under canopy than in the open (interception).
  double open = 0, covered = 0;
  int no = 0, nc = 0;
  for (int j = 0; j < w.snow.ny(); j += 3)
    for (int i = 0; i < w.snow.nx(); i += 3) {
      const Eigen::Vector2d p = w.snow.node(i, j);
      if (w.paths.corridor(p).edge_distance < 2 || plowed(w, p)) continue;
      const double c = w.canopy.sample(p);
      if (c < 0.05) open += w.snow.at(i, j), ++no;
      if (c > 0.8) covered += w.snow.at(i, j), ++nc;
    }
  EXPECT_GT(no, 100);
  EXPECT_GT(nc, 100);
  if (no == 0 || nc == 0) return;
  EXPECT_GT(open / no, 1.3 * covered / nc);
}

TEST(SimWorld, SameSeedSameWorldOtherSeedOtherWorld) {
  WorldConfig small;
  small.margin = 20;
  small.forest_band = 15;
  const World a = generate_world(small, 7), b = generate_world(small, 7);
  EXPECT_EQ(a.hash(), b.hash());
  EXPECT_EQ(a.trees.size(), b.trees.size());
  WorldConfig denser = small;
  denser.tree_density = 0.08;
  EXPECT_NE(generate_world(denser, 7).hash(), a.hash());  // the configuration matters too
  // Another seed: other paths (and so everything built on them).
  const PathNetwork other = generate_paths(8);
  EXPECT_GT((other.a.at(700) - a.paths.a.at(700)).norm(), 1.0);
}

// One test for the full world's checks: each test runs in its own process under CTest, and the world takes
// seconds to generate.
TEST(SimWorld, FullWorldMatchesTheReport) {
  const World& w = shared_world();
  {
    SCOPED_TRACE("path network (§4.3)");
    check_path_network(w);
  }
  {
    SCOPED_TRACE("trails drivable and clear");
    check_trails_drivable(w);
  }
  {
    SCOPED_TRACE("forest and snow");
    check_forest_and_snow(w);
  }
}

}  // namespace
}  // namespace wiln::sim

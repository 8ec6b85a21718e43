// Closed loop over a few hundred metres (issue 6, "Tests in CI: a short closed loop (a few hundred metres,
// reduced world)"): the first ≈ 200 m of path C — the forest road, its bends and the cabin clearing — taught by
// the scripted operator and repeated by wiln at v_nom = 1.5 m/s, from its start in clear weather and from its
// end in snowfall, with the issue's acceptance bounds. The world is reduced (terrain margin 60 m instead of
// 150 m, trees within 40 m of a path instead of 60 m: fewer triangles to build, a forest of the same density
// along the road) and the pipeline runs the one-core profile (config/profiles/one-core.yaml: ρ 0.2 m, η_s
// 0.15), so that the three runs take ≈ 3.5 min of wall time (≈ 4.7 min of CPU: the teach's background threads); Table 1's parameters are closed-loop tested over 45 m in
// test_closed_loop.cpp and over the whole paths in BENCHMARKS.md.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "closed_loop_checks.hpp"
#include "test_support.hpp"
#include "wiln/closed_loop/closed_loop.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/store/map_database.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

namespace fs = std::filesystem;
using namespace wiln;

namespace {

test::TaughtRoad& fixture() {
  static test::TaughtRoad f("long", [] {
    sim::SimConfig c = test::default_sim_config();
    c.world.margin = 60.0;
    c.world.forest_band = 40.0;
    return c;
  }(), 3, "config/profiles/one-core.yaml", "C", "C-200", 170);  // 2 s at rest, then ≈ 200 m
  return f;
}

}  // namespace

TEST(ClosedLoopLong, TeachOfTwoHundredMetres) {
  auto& f = fixture();
  const auto& s = f.teach.summary;
  std::printf("[ measured ] teach: %.1f m, %lld sweeps, localization error median %.3f max %.3f m, processing "
              "median %.1f ms\n",
              s.distance_m, static_cast<long long>(s.sweeps), s.localization_error_median_m,
              s.localization_error_max_m, s.processing_ms_median);
  EXPECT_EQ(s.collisions, 0);
  EXPECT_GT(s.distance_m, 190.0);
  // The teach's drift against ground truth over 200 m at the profile's density (measured 0.12–0.15 m max).
  EXPECT_LT(s.localization_error_max_m, 0.30);
  store::MapDatabase db(f.db, store::MapDatabase::Access::ReadOnly);
  EXPECT_EQ(db.info("C-200").metadata.extra.at("complete"), "true");
  // One pose every d_ref = 5 cm, checked at the prior's 100 Hz: 5–6.5 cm apart.
  const double poses = static_cast<double>(db.read_trajectory("C-200", "path").size());
  EXPECT_GT(poses, s.distance_m / 0.065);
  EXPECT_LT(poses, s.distance_m / 0.05 + 2);
  EXPECT_TRUE(db.check().sound());
}

TEST(ClosedLoopLong, RepeatInClearWeather) {
  auto& f = fixture();
  const auto out = f.repeat(f.repeat_options());
  test::expect_repeat_meets_issue_bounds(out.summary, "200 m repeat, clear");
  EXPECT_GT(out.summary.distance_m, 190.0);
  EXPECT_LE(out.summary.localization_error_median_m, 0.10);
}

TEST(ClosedLoopLong, RepeatFromTheEndInSnowfall) {
  auto& f = fixture();
  closed_loop::RepeatRunOptions r = f.repeat_options(true);
  r.seed = 11;
  const auto out = f.repeat(r, "snowfall");
  test::expect_repeat_meets_issue_bounds(out.summary, "200 m repeat from the end, snowfall");
  EXPECT_GT(out.summary.distance_m, 190.0);
}

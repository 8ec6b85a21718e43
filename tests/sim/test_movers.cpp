// Movers (people, cars) during a run: off by default, deterministic from the world seed, and the lidar sees
// them move by the distance their speed predicts — what a dynamic-point filter must cope with.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "shared_world.hpp"
#include "wiln/sim/lidar.hpp"
#include "wiln/sim/movers.hpp"
#include "wiln/sim/recording.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/sim/simulator.hpp"

namespace wiln::sim {
namespace {

Path straight(double y, double x0, double x1) {
  Path p;
  p.name = "test";
  for (double x = x0; x <= x1 + 1e-9; x += 1.0) {
    p.points.emplace_back(x, y);
    p.widths.push_back(4.0);
    p.kinds.push_back(PathKind::FootTrail);
  }
  p.finalize();
  return p;
}

// Centroid (x) and count of the points of a static sweep that lie above the flat ground: the mover.
std::pair<double, int> mover_points(Lidar& lidar, const Scene& scene, const Movers& movers, double t0) {
  const PointCloud c = lidar.sweep(scene, t0, [](double) { return Isometry3::Identity(); }, nullptr, &movers);
  double sx = 0;
  int n = 0;
  for (PointCloud::Index i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = lidar.extrinsic() * c.point(i).cast<double>();
    if (p.z() > 0.15) sx += p.x(), ++n;
  }
  return {n ? sx / n : 0.0, n};
}

TEST(SimMovers, LidarSeesAPersonWalkAtItsSpeed) {
  const World w = flat_world(60);
  const Scene scene(w);
  Mover m;
  m.kind = "person";
  m.path = straight(8.0, -30, 30);
  m.arc0 = 10;  // x = −20 … +20, starting at x = −20 + phase
  m.arc1 = 50;
  m.speed = 1.3;
  m.phase = 5;  // x = −15 at t = 0
  const Movers movers(w, {m});
  Eigen::Matrix<double, 6, 1> body;
  body << -1.065, -0.76, 0, 1.065, 0.76, 0.85;
  Lidar lidar(LidarConfig{}, 4, body);
  const auto [x0, n0] = mover_points(lidar, scene, movers, 0.0);
  const auto [x1, n1] = mover_points(lidar, scene, movers, 10.0);
  std::printf("person: %d points at x = %.2f, then %d points at x = %.2f\n", n0, x0, n1, x1);
  // 0.5 × 1.8 m at 17 m / 8 m: tens to hundreds of returns.
  EXPECT_GT(n0, 30);
  EXPECT_GT(n1, n0);  // closer to the sensor at t = 10 s (x = −2)
  // The visible faces lie within the box's half length (0.25 m) of its centre (x = −15, then −2), plus the
  // 2 cm range noise: which faces are seen changes with the bearing, hence 0.35 m and 0.5 m.
  EXPECT_NEAR(x0, -15.0, 0.35);
  EXPECT_NEAR(x1 - x0, 1.3 * 10.0, 0.5);
  // Back and forth: at t = 40 s it has walked 52 m from x = −15: 35 m to the end (x = 20), 17 m back: x = 3.
  EXPECT_NEAR(movers.box(0, 40.0).base.x(), 3.0, 1e-6);
}

TEST(SimMovers, OffByDefaultAndDeterministicFromTheWorldSeed) {
  EXPECT_EQ(SimConfig{}.movers.count, 0);
  const World& w = shared_world();
  MoversConfig c;
  c.count = 12;
  const Movers a(w, c), b(w, c);
  ASSERT_EQ(a.movers().size(), 12u);
  int cars = 0;
  double moved = 0;
  for (std::size_t k = 0; k < 12; ++k) {
    const MoverBox p = a.box(k, 7.5), q = b.box(k, 7.5);
    EXPECT_EQ(p.base, q.base);
    EXPECT_EQ(p.yaw, q.yaw);
    cars += a.movers()[k].kind == "car";
    moved += (a.box(k, 10.0).base - a.box(k, 0.0).base).head<2>().norm() / 12;
    // On its path, within the corridor, standing on the ground.
    const Mover& m = a.movers()[k];
    const auto near = m.path.nearest(p.base.head<2>());
    EXPECT_LT(near.distance, 0.5 * m.path.width_at(near.arc) + 1e-6) << "mover " << k;
    EXPECT_NEAR(p.base.z(), w.ground_height(p.base.head<2>()), 1e-6);
  }
  EXPECT_GT(cars, 0);
  EXPECT_LT(cars, 12);
  EXPECT_GT(moved, 5.0);  // people walk ≈ 13 m and cars ≈ 40 m in 10 s (less where they turn back)
}

// Closed loop: the Simulator's own sweeps contain the configured movers, where their ground truth says.
TEST(SimMovers, SimulatorSweepsContainTheMovers) {
  const World& w = shared_world();
  SimConfig c;
  c.gnss.enabled = false;
  c.movers.count = 6;
  auto scene = std::make_shared<const Scene>(w);
  Simulator with(w, c, 1, scene);
  c.movers.count = 0;
  Simulator without(w, c, 1, scene);
  ASSERT_EQ(with.movers().movers().size(), 6u);
  EXPECT_TRUE(without.movers().empty());
  // Stand 6 m beside mover 0's position at t = 0.05 s (mid-sweep), facing it.
  const MoverBox b = with.movers().box(0, 0.05);
  const Eigen::Vector2d at = b.base.head<2>() + 6.0 * Eigen::Vector2d(-std::sin(b.yaw), std::cos(b.yaw));
  const double face = b.yaw - M_PI / 2;
  auto inside = [&](const StepOutput& out) {
    int n = 0;
    const PointCloud& cl = out.sweeps.at(0);
    const auto& time = cl.descriptor(descriptor::kTime);
    for (PointCloud::Index i = 0; i < cl.size(); ++i) {
      const MoverBox m = with.movers().box(0, cl.stamp + time(0, i));
      const Eigen::Vector3d p = with.vehicle().pose() * with.lidar().extrinsic() * cl.point(i).cast<double>();
      const Eigen::Vector3d q = p - m.base;
      const double lx = std::cos(m.yaw) * q.x() + std::sin(m.yaw) * q.y(), ly = -std::sin(m.yaw) * q.x() + std::cos(m.yaw) * q.y();
      n += std::abs(lx) < m.half_length + 0.1 && std::abs(ly) < m.half_width + 0.1 && q.z() > 0.2 && q.z() < m.height + 0.1;
    }
    return n;
  };
  with.reset(at.x(), at.y(), face);
  without.reset(at.x(), at.y(), face);
  const int n_with = inside(with.step(0.1, {0, 0})), n_without = inside(without.step(0.1, {0, 0}));
  std::printf("points inside mover 0 (%s): %d with movers, %d without\n", with.movers().movers()[0].kind.c_str(),
              n_with, n_without);
  EXPECT_GT(n_with, 50);
  EXPECT_LT(n_without, n_with / 10);

  // A recorded run carries the movers' ground truth: one row per mover per sweep.
  const auto dir = std::filesystem::temp_directory_path() / ("wiln_sim_movers_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  {
    RunRecorder rec(dir, /*write_sweeps=*/false);
    rec.write(with.step(0.3, {0, 0}));
    rec.finish(with, {});
  }
  std::ifstream f(dir / "movers.csv");
  std::string line;
  int rows = -1;  // the header
  while (std::getline(f, line)) ++rows;
  EXPECT_EQ(rows, 3 * 6);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace wiln::sim

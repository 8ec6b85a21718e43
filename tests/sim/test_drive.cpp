// The closed loop end to end: the operator drives a path of the full world, the recorder writes the
// documented run layout, and a saved world loads back identical.
#include <gtest/gtest.h>
#include <zlib.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <yaml-cpp/yaml.h>

#include "shared_world.hpp"
#include "test_support.hpp"
#include "wiln/core/config.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/sim/drive.hpp"
#include "wiln/sim/operator.hpp"
#include "wiln/sim/simulator.hpp"
#include "wiln/sim/world_io.hpp"

namespace wiln::sim {
namespace {

std::filesystem::path temp_dir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() / ("wiln_sim_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  return p;
}

size_t lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  size_t n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

// Path C's round trip: turns on the spot at the gazebo and comes back to the garage.
void check_round_trip(const World& w) {
  SCOPED_TRACE("path C round trip");
  const Path path = w.paths.drive_path("C");
  Operator op(path, OperatorConfig{}, 4);
  Vehicle veh(VehicleConfig{}, 4);
  veh.reset(w, path.points[0].x(), path.points[0].y(), path.heading_at(0.5));
  for (double t = 0; t < 1200 && !op.done(); t += 0.05) {
    const Command c = op.command(veh.state().x, veh.state().y, veh.state().yaw, 0.05);
    for (int k = 0; k < 5; ++k) ASSERT_FALSE(veh.step(w, c, 0.01).has_value());
  }
  ASSERT_TRUE(op.done());
  EXPECT_LT((Eigen::Vector2d(veh.state().x, veh.state().y) - path.points.front()).norm(), 1.5);  // back at the garage
}

// One test on the full world (each CTest test is its own process, and the world takes seconds to build).
TEST(SimDrive, OperatorDrivesPathsLikeAPerson) {
  // No lidar needed to judge the driving: step the vehicle and operator directly on path B's foot trail.
  const World& w = shared_world();
  const Path path = w.paths.drive_path("B");
  OperatorConfig oc;
  Operator op(path, oc, 3);
  Vehicle veh(VehicleConfig{}, 3);
  veh.reset(w, path.points[0].x(), path.points[0].y(), path.heading_at(0.5));
  double t = 0, vmax = 0, worst_cross = 0, vsum = 0;
  int collisions = 0, n = 0;
  while (!op.done() && t < 2000) {
    const auto& s = veh.state();
    const Command c = op.command(s.x, s.y, s.yaw, 0.05);
    for (int k = 0; k < 5; ++k)
      if (veh.step(w, c, 0.01)) ++collisions;
    t += 0.05;
    vmax = std::max(vmax, veh.state().v);
    vsum += veh.state().v, ++n;
    worst_cross = std::max(worst_cross, op.cross_track());
  }
  EXPECT_TRUE(op.done()) << "stopped at " << op.progress() << " of " << path.length() << " m";
  EXPECT_EQ(collisions, 0);
  EXPECT_LT(vmax, 1.5);
  EXPECT_GT(vsum / n, 0.9);     // ≈ 1–1.5 m/s, slower in curves
  EXPECT_LT(worst_cross, 1.0);  // stays well inside a ≥ 3 m foot trail
  check_round_trip(w);
}

TEST(SimDrive, RecordsTheDocumentedLayout) {
  WorldConfig small;  // a small world: the scene builds in a fraction of the full one's time
  small.margin = 20;
  small.forest_band = 15;
  const World w = generate_world(small, 5);
  const auto dir = temp_dir("run");
  SimConfig c;
  c.weather.precipitation = "snowfall";
  DriveOptions o;
  o.path = "C";
  o.duration = 2.0;
  o.seed = 5;
  const DriveSummary s = run_drive(w, c, o, dir);
  EXPECT_EQ(s.sweeps, 20);
  EXPECT_NEAR(s.duration, 2.0, 1e-9);
  EXPECT_EQ(lines(dir / "sweeps.csv"), 21u);
  EXPECT_EQ(lines(dir / "lidar_poses.tum"), 21u);
  EXPECT_EQ(lines(dir / "imu.csv"), 1u + 198u);  // central differences: the first sample needs two steps
  EXPECT_EQ(lines(dir / "wheels.csv"), 1u + 8u);
  EXPECT_EQ(lines(dir / "gnss.csv"), 1u + 10u);
  EXPECT_EQ(lines(dir / "ground_truth.tum"), 1u + 200u);
  const PointCloud cloud = io::read_cloud(dir / "sweeps/000003.ply");
  EXPECT_GT(cloud.size(), 30000);
  EXPECT_TRUE(cloud.has(descriptor::kTime));
  EXPECT_TRUE(cloud.has(descriptor::kRing));
  EXPECT_TRUE(cloud.has(descriptor::kIntensity));
  const YAML::Node m = YAML::LoadFile((dir / "manifest.yaml").string());
  EXPECT_EQ(m["format"].as<std::string>(), "wiln-sim-run");
  EXPECT_EQ(m["version"].as<int>(), 1);
  EXPECT_EQ(m["world"]["hash"].as<std::string>(), hex64(w.hash()));
  EXPECT_EQ(m["files"]["sweeps"]["count"].as<int>(), 20);
  EXPECT_EQ(m["config"]["sim"]["weather"]["precipitation"].as<std::string>(), "snowfall");
  EXPECT_THROW(run_drive(w, c, o, dir), Error);  // never overwrites a run
  std::filesystem::remove_all(dir);
}

TEST(SimDrive, SavedWorldLoadsBackIdentical) {
  WorldConfig small;
  small.margin = 20;
  small.forest_band = 15;
  const World w = generate_world(small, 99);
  const auto dir = temp_dir("world");
  save_world(w, dir);
  for (const char* f : {"world.yaml", "paths.csv", "trees.csv", "buildings.csv", "world.svg", "world.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  // world.png is a valid PNG (signature, CRCs, IHDR, inflated scanlines) of the top view, 1 m per pixel.
  {
    std::ifstream in(dir / "world.png", std::ios::binary);
    const std::string png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(png.size(), 8u);
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    auto u32 = [&](std::size_t at) {
      std::uint32_t v = 0;
      for (int k = 0; k < 4; ++k) v = v << 8 | static_cast<unsigned char>(png[at + k]);
      return v;
    };
    std::uint32_t width = 0, height = 0;
    std::string idat;
    bool end = false;
    for (std::size_t at = 8; at + 12 <= png.size() && !end;) {
      const std::uint32_t len = u32(at);
      const std::string type = png.substr(at + 4, 4);
      ASSERT_LE(at + 12 + len, png.size());
      const auto crc = static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(png.data() + at + 4), len + 4));
      EXPECT_EQ(crc, u32(at + 8 + len)) << type;
      if (type == "IHDR") width = u32(at + 8), height = u32(at + 12);
      if (type == "IDAT") idat += png.substr(at + 8, len);
      end = type == "IEND";
      at += 12 + len;
    }
    EXPECT_TRUE(end);
    const Image img = world_image(w);
    EXPECT_EQ(width, static_cast<std::uint32_t>(img.width));
    EXPECT_EQ(height, static_cast<std::uint32_t>(img.height));
    uLongf n = static_cast<uLongf>(height) * (3 * width + 1);
    std::string raw(n, '\0');
    ASSERT_EQ(uncompress(reinterpret_cast<Bytef*>(raw.data()), &n, reinterpret_cast<const Bytef*>(idat.data()),
                         static_cast<uLong>(idat.size())), Z_OK);
    EXPECT_EQ(n, static_cast<uLongf>(height) * (3 * width + 1));
    // The garage marker's centre is black, at the garage's pixel.
    const Eigen::Vector2d g = w.paths.place("garage").position;
    const int i = static_cast<int>(g.x() - w.bare.origin().x()), j = static_cast<int>(w.bare.max_corner().y() - g.y());
    const std::size_t px = static_cast<std::size_t>(j) * (3 * width + 1) + 1 + 3 * static_cast<std::size_t>(i);
    EXPECT_EQ(raw[px], 0);
    EXPECT_EQ(raw[px + 1], 0);
    EXPECT_EQ(raw[px + 2], 0);
  }
  const World back = load_world(dir);
  EXPECT_EQ(back.hash(), w.hash());
  // A tampered recipe is refused instead of silently giving another world.
  {
    std::ifstream in(dir / "world.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.replace(text.find("seed: 99"), 8, "seed: 98");
    std::ofstream(dir / "world.yaml") << text;
  }
  EXPECT_THROW(load_world(dir), Error);
  std::filesystem::remove_all(dir);
}

TEST(SimDrive, ShippedConfigReadsStrictly) {
  // config/sim.yaml must hold only known keys, and its values must be the built-in defaults.
  const YAML::Node root = config::load_file((test::source_dir() / "config/sim.yaml").string());
  const SimConfig c = read_sim_config(config::Section(root["sim"], "sim"));
  EXPECT_EQ(to_yaml(c), to_yaml(SimConfig{}));
  const YAML::Node bad = config::load_string("sim:\n  lidar:\n    rate_hzz: 5\n");
  EXPECT_THROW(read_sim_config(config::Section(bad["sim"], "sim")), ConfigError);
  const YAML::Node two = config::load_string("sim:\n  gnss:\n    antenna: [0, 1]\n");
  try {
    read_sim_config(config::Section(two["sim"], "sim"));
    ADD_FAILURE() << "a two-value antenna was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("gnss.antenna"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wiln::sim

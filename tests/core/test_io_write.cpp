// Writers: random clouds (fresh seed each run) round-trip bit-exactly through binary PLY and binary PCD with
// every descriptor; writes are atomic (no temporary left behind, failure leaves the old file untouched).
#include <gtest/gtest.h>

#include <fstream>

#include "test_io_helpers.hpp"
#include "test_support.hpp"
#include "wiln/core/io/io.hpp"

using namespace wiln;

namespace {

PointCloud random_cloud(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> nd(0, 3000);
  std::uniform_real_distribution<float> pos(-200.0f, 200.0f);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  const int n = nd(rng);
  PointCloud c(n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) c.points()(k, i) = pos(rng);
    // Some extreme magnitudes and denormals: float bits must survive exactly.
    if (i % 97 == 5) c.point(i).x() = 3.0e38f;
    if (i % 89 == 7) c.point(i).y() = 1.0e-42f;
  }
  std::bernoulli_distribution coin(0.6);
  if (coin(rng)) {
    auto& nrm = c.add_descriptor(descriptor::kNormals, 3, 0.0f, true);
    // Element-wise: GCC 12 warns falsely (-Warray-bounds) on small fixed Eigen temporaries here.
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) nrm(k, i) = unit(rng);
      nrm.col(i) /= std::max(nrm.col(i).norm(), 1e-6f);
    }
  }
  if (coin(rng)) {
    auto& in = c.add_descriptor(descriptor::kIntensity, 1);
    for (int i = 0; i < n; ++i) in(0, i) = std::abs(pos(rng));
  }
  if (coin(rng)) {
    auto& t = c.add_descriptor(descriptor::kTime, 1);
    for (int i = 0; i < n; ++i) t(0, i) = 0.05f * (unit(rng) + 1.0f);
  }
  if (coin(rng)) {
    auto& r = c.add_descriptor(descriptor::kRing, 1);
    for (int i = 0; i < n; ++i) r(0, i) = static_cast<float>(i % 128);
  }
  if (coin(rng)) {
    auto& o = c.add_descriptor(descriptor::kObservationDirection, 3, 0.0f, true);
    for (int i = 0; i < n; ++i) o.col(i) = -c.point(i);
  }
  if (coin(rng)) {
    auto& f = c.add_descriptor("features", 5);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 5; ++k) f(k, i) = unit(rng);
  }
  if (coin(rng)) {
    auto& p = c.add_descriptor(descriptor::kProbabilityDynamic, 1);
    for (int i = 0; i < n; ++i) p(0, i) = 0.5f * (unit(rng) + 1.0f);
  }
  if (coin(rng)) {
    auto& v = c.add_descriptor("velocity_xy", 2);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 2; ++k) v(k, i) = unit(rng);
  }
  if (coin(rng)) c.stamp = 1690309709.0 + static_cast<double>(unit(rng));
  if (coin(rng)) c.frame = "velodyne";
  return c;
}

void expect_no_temporaries(const std::filesystem::path& dir) {
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << "leftover " << e.path();
}

}  // namespace

TEST(IoWrite, RandomCloudsRoundTripPlyAndPcd) {
  WILN_SEEDED_RNG();
  test::TempDir dir;
  io::ReadOptions keep;
  keep.keep_invalid = true;  // a random point is never invalid, but the writer must not depend on it
  for (int trial = 0; trial < 12; ++trial) {
    const PointCloud c = random_cloud(rng);
    SCOPED_TRACE("trial " + std::to_string(trial) + ", " + std::to_string(c.size()) + " points, " +
                 std::to_string(c.descriptors().size()) + " descriptors");
    for (const char* ext : {".ply", ".pcd"}) {
      SCOPED_TRACE(ext);
      const auto path = dir / (std::string("cloud") + ext);
      io::write_cloud(path, c);
      io::ReadStats st;
      const PointCloud r = io::read_cloud(path, keep, &st);
      EXPECT_EQ(st.points_in_file, c.size());
      test::expect_same_cloud(c, r);
      EXPECT_EQ(r.stamp, c.stamp);
      EXPECT_EQ(r.frame, c.frame);
    }
  }
  expect_no_temporaries(dir.path);
}

TEST(IoWrite, RealScanRoundTrip) {
  WILN_REQUIRE_DATA("norlab_icp_mapper/scans/cloud_1690309709_285305600.vtk");
  const PointCloud c = io::read_cloud(data_path_);
  test::TempDir dir;
  for (const char* leaf : {"scan.ply", "scan.pcd"}) {
    io::write_cloud(dir / leaf, c);
    test::expect_same_cloud(c, io::read_cloud(dir / leaf));
  }
}

TEST(IoWrite, AtomicReplaceAndFailureLeavesNoPartialFile) {
  test::TempDir dir;
  PointCloud a(2);
  a.points() << 1, 2, 3, 4, 5, 6;
  const auto path = dir / "a.ply";
  io::write_cloud(path, a);
  const std::string before = test::slurp(path);

  // A name a header cannot hold: the write fails before touching the file.
  PointCloud bad = a;
  bad.add_descriptor("bad name", 1);
  EXPECT_THROW(io::write_cloud(path, bad), Error);
  EXPECT_EQ(test::slurp(path), before);

  // Replacing works and leaves only the target.
  PointCloud b(1);
  b.points() << 7, 8, 9;
  io::write_cloud(path, b);
  EXPECT_EQ(io::read_cloud(path).size(), 1);
  expect_no_temporaries(dir.path);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path), std::filesystem::directory_iterator()), 1);

  // Missing folder, unsupported extension.
  test::expect_file_error([&] { io::write_cloud(dir / "no/such/dir/a.pcd", a); });
  EXPECT_FALSE(std::filesystem::exists(dir / "no"));
  test::expect_file_error([&] { io::write_cloud(dir / "a.vtk", a); });
  EXPECT_FALSE(std::filesystem::exists(dir / "a.vtk"));

  // The target is a directory: rename fails, the temporary is removed.
  std::filesystem::create_directory(dir / "d.pcd");
  std::filesystem::create_directory(dir / "d.pcd" / "x");
  test::expect_file_error([&] { io::write_cloud(dir / "d.pcd", a); });
  expect_no_temporaries(dir.path);
}

TEST(IoWrite, CommitFileMovesAFinishedFileIntoPlace) {
  test::TempDir dir;
  const auto tmp = dir / ".t.tmp", target = dir / "t.txt";
  {
    std::ofstream(tmp) << "new";
  }
  std::ofstream(target) << "old";
  io::commit_file(tmp, target);
  EXPECT_EQ(test::slurp(target), "new");
  EXPECT_FALSE(std::filesystem::exists(tmp));
  // No temporary: an error naming the target, the old file kept.
  try {
    io::commit_file(tmp, target);
    ADD_FAILURE() << "a missing temporary file must be an error";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("t.txt"), std::string::npos) << e.what();
  }
  EXPECT_EQ(test::slurp(target), "new");
  // The target is a folder that is not empty: rename fails and the temporary is removed.
  std::filesystem::create_directories(dir / "d" / "x");
  { std::ofstream(tmp) << "x"; }
  test::expect_file_error([&] { io::commit_file(tmp, dir / "d"); });
  EXPECT_FALSE(std::filesystem::exists(tmp));
}

TEST(IoWrite, EmptyCloud) {
  test::TempDir dir;
  for (const char* leaf : {"e.ply", "e.pcd"}) {
    io::write_cloud(dir / leaf, PointCloud());
    EXPECT_EQ(io::read_cloud(dir / leaf).size(), 0);
  }
}

TEST(IoWrite, NamesThatWouldNotReadBackAreRefused) {
  test::TempDir dir;
  PointCloud c(1);
  c.points() << 1, 2, 3;
  c.add_descriptor("hist", 2);
  c.add_descriptor("hist_2", 1);  // PLY would flatten to hist_0 hist_1 hist_2: one 3-D "hist" on reading
  EXPECT_THROW(io::write_cloud(dir / "a.ply", c), Error);
  EXPECT_NO_THROW(io::write_cloud(dir / "a.pcd", c));  // PCD keeps COUNT 2: no ambiguity
  PointCloud r(1);
  r.points() << 1, 2, 3;
  r.add_descriptor("reflectance", 1);  // would read back as "intensity"
  EXPECT_THROW(io::write_cloud(dir / "r.ply", r), Error);
  PointCloud p(1);
  p.points() << 1, 2, 3;
  p.add_descriptor("rgb", 1);  // PCD's packed colour
  EXPECT_THROW(io::write_cloud(dir / "p.pcd", p), Error);
  EXPECT_NO_THROW(io::write_cloud(dir / "p.ply", p));
  EXPECT_FALSE(std::filesystem::exists(dir / "a.ply"));
  EXPECT_FALSE(std::filesystem::exists(dir / "r.ply"));
  EXPECT_FALSE(std::filesystem::exists(dir / "p.pcd"));
}

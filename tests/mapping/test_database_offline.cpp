// The map database as cell storage, and offline map building: a teach into a database file, a repeat that only
// reads it and registers against it; build_map_offline with and without registration, on synthetic scans and on
// norlab_icp_mapper's real scans.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "synthetic_scans.hpp"
#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/mapping/database_cell_storage.hpp"
#include "wiln/mapping/offline.hpp"
#include "wiln/registration/icp.hpp"

using namespace wiln;
using namespace wiln::mapping;

namespace {

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    path = std::filesystem::temp_directory_path() /
           ("wiln_mapping_test_" + std::to_string(::getpid()) + "_" + std::to_string(std::random_device{}()));
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
};

MappingConfig db_config() {
  MappingConfig c;
  c.reference.background = false;
  c.input_filters.clear();
  c.dynamic_filter.eps_d = 0.03;  // the synthetic scans' 2 cm noise
  return c;
}

// Scans of the yard along a line, with their true poses.
std::vector<OfflineScan> yard_scans(std::mt19937_64& rng, int n, double step) {
  const test::Scene scene = test::yard_scene();
  std::vector<OfflineScan> scans;
  for (int k = 0; k < n; ++k) {
    OfflineScan s;
    s.T_map_sensor = test::pose_xyz_yaw(-8.0 + step * k, 0.3 * std::sin(0.3 * k), 1.2, 0.05 * k);
    s.cloud = test::scan_scene(scene, s.T_map_sensor, rng);
    scans.push_back(std::move(s));
  }
  return scans;
}

}  // namespace

TEST(DatabaseStorage, TeachThenRepeatFromTheFile) {
  WILN_SEEDED_RNG();
  TempDir tmp;
  const auto db = tmp.path / "maps.db";
  {
    store::MapDatabase d(db, store::MapDatabase::Access::ReadWrite);
    d.create_map("yard", store::MapMetadata{});
  }
  const auto scans = yard_scans(rng, 8, 1.0);
  std::int64_t local = 0;
  PointCloud taught;
  {
    Mapper teach(db_config(), std::make_shared<DatabaseCellStorage>(db, "yard", true), MapMode::Teach);
    for (const auto& s : scans) teach.update(s.cloud, s.T_map_sensor);
    teach.flush();
    local = teach.local_points();
    taught = teach.global_map();
  }
  {
    store::MapDatabase d(db, store::MapDatabase::Access::ReadOnly);
    const auto info = d.info("yard");
    EXPECT_EQ(info.points, local);
    EXPECT_GT(info.cells, 0);
  }
  // Repeat: read-only storage; the reference registers a scan from a perturbed prior back to its pose.
  Mapper repeat(db_config(), std::make_shared<DatabaseCellStorage>(db, "yard", false), MapMode::Repeat);
  const Isometry3 truth = test::pose_xyz_yaw(-3.5, 0.4, 1.2, 0.2);
  repeat.localize(truth);
  const auto ref = repeat.reference();
  ASSERT_TRUE(ref);
  EXPECT_EQ(ref->size(), local);
  EXPECT_EQ(repeat.global_map().size(), taught.size());
  EXPECT_EQ(LocalMap::checksum(repeat.global_map()), LocalMap::checksum(taught));
  registration::Icp icp(registration::IcpConfig{});
  icp.set_reference(ref);
  const PointCloud scan = test::scan_scene(test::yard_scene(), truth, rng);
  const Isometry3 prior = truth * from_xyz_rpy(0.3, -0.2, 0.0, 0, 0, 0.03);
  const auto res = icp.register_reading(scan, prior);
  ASSERT_TRUE(res.usable()) << res.message;
  const PoseError e = pose_error(res.transform, truth);
  EXPECT_LT(e.translation, 0.03);
  EXPECT_LT(e.rotation, 0.003);
  EXPECT_THROW(Mapper(db_config(), std::make_shared<DatabaseCellStorage>(db, "nowhere", false), MapMode::Repeat), Error);
}

TEST(DatabaseStorage, AMapReplacedWhileInUseIsAnErrorNotAnotherMapsCells) {
  // A repeat reads its map's cells as it drives. If a teach or `map build --replace` swaps another map in under the
  // same name meanwhile (another frame, other cells), the storage must not go on with the new map's cells.
  TempDir tmp;
  const auto db = tmp.path / "maps.db";
  const PointCloud cell = [] {
    PointCloud c(3);
    c.points() << 1, 2, 3, 1, 2, 3, 1, 2, 3;
    return c;
  }();
  {
    store::MapDatabase d(db, store::MapDatabase::Access::ReadWrite);
    d.create_map("yard", store::MapMetadata{});
    d.write_cell("yard", {0, 0, 0}, cell);
  }
  DatabaseCellStorage reader(db, "yard", false);
  ASSERT_TRUE(reader.read({0, 0, 0}));
  EXPECT_EQ(reader.keys().size(), 1u);
  {  // replaced, as --replace does it: built under the staging name, then renamed onto the old one
    store::MapDatabase d(db, store::MapDatabase::Access::ReadWrite);
    const std::string staging = d.name_to_build("yard", true);
    d.create_map(staging, store::MapMetadata{});
    d.write_cell(staging, {0, 0, 0}, cell);
    d.rename_map(staging, "yard", true);
  }
  const auto message = [&](const auto& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { (void)reader.read({0, 0, 0}); }).find("map 'yard' in " + db.string() + " was replaced"),
            std::string::npos);
  EXPECT_NE(message([&] { (void)reader.keys(); }).find("was replaced"), std::string::npos);
  // A storage opened now reads the new map; one whose map is then removed says so.
  DatabaseCellStorage fresh(db, "yard", false);
  EXPECT_TRUE(fresh.read({0, 0, 0}));
  {
    store::MapDatabase d(db, store::MapDatabase::Access::ReadWrite);
    d.remove_map("yard");
    d.create_map("yard", store::MapMetadata{}, true);  // the same name again: a new id, never the old one
  }
  EXPECT_NE(message([&] { (void)fresh.read({0, 0, 0}); }).find("was replaced"), std::string::npos);
  // A writer (a teach's storage) whose map is replaced under it does not write into the replacement.
  DatabaseCellStorage writer(db, "yard", true);
  {
    store::MapDatabase d(db, store::MapDatabase::Access::ReadWrite);
    d.create_map("yard", store::MapMetadata{}, true);
  }
  EXPECT_NE(message([&] { writer.write({{CellKey{1, 0, 0}, &cell}}); }).find("was replaced"), std::string::npos);
  store::MapDatabase d(db, store::MapDatabase::Access::ReadOnly);
  EXPECT_EQ(d.info("yard").cells, 0);
}

TEST(Offline, BuildsTheSameMapAsTheOnlineMapper) {
  WILN_SEEDED_RNG();
  TempDir tmp;
  OfflineOptions o;
  o.mapping = db_config();
  const auto scans = yard_scans(rng, 6, 1.0);
  auto storage = std::make_shared<InMemoryCellStorage>();
  const OfflineResult r = build_map_offline(scans_from(scans), storage, o);
  ASSERT_EQ(r.scans.size(), scans.size());
  EXPECT_EQ(r.map_points, storage->points());
  Mapper online(o.mapping, std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  for (const auto& s : scans) online.update(s.cloud, s.T_map_sensor);
  EXPECT_EQ(online.global_map().size(), r.map_points);
  PointCloud stored;
  for (const auto& [k, c] : storage->contents()) stored.append(c);
  EXPECT_EQ(LocalMap::checksum(online.global_map()), LocalMap::checksum(stored));
  // Into a database file; an existing map is refused unless replaced.
  const auto db = tmp.path / "offline.db";
  const OfflineResult rd = build_map_offline(scans_from(scans), db, "yard", store::MapMetadata{}, o);
  EXPECT_EQ(rd.map_points, r.map_points);
  EXPECT_THROW(build_map_offline(scans_from(scans), db, "yard", store::MapMetadata{}, o), Error);
  EXPECT_NO_THROW(build_map_offline(scans_from(scans), db, "yard", store::MapMetadata{}, o, true));
  store::MapMetadata wrong;
  wrong.cell_size = 10;
  EXPECT_THROW(build_map_offline(scans_from(scans), db, "other", wrong, o), Error);
}

// With registration, odometry-like poses drifting by 2 cm and 0.1° per scan are corrected back to the truth.
TEST(Offline, RegistrationCorrectsDriftingPoses) {
  WILN_SEEDED_RNG();
  OfflineOptions o;
  o.mapping = db_config();
  o.register_scans = true;
  auto scans = yard_scans(rng, 12, 0.8);
  std::vector<Isometry3> truth;
  Isometry3 drift = Isometry3::Identity();
  for (auto& s : scans) {
    truth.push_back(s.T_map_sensor);
    s.T_map_sensor = drift * s.T_map_sensor;
    drift = from_xyz_rpy(0.02, -0.015, 0, 0, 0, 0.0017) * drift;
  }
  const OfflineResult r = build_map_offline(scans_from(scans), std::make_shared<InMemoryCellStorage>(), o);
  ASSERT_EQ(r.scans.size(), scans.size());
  EXPECT_FALSE(r.scans[0].registered);  // the first scan starts the map
  double worst_in = 0, worst_out = 0;
  for (std::size_t i = 1; i < r.scans.size(); ++i) {
    EXPECT_TRUE(r.scans[i].registered) << i << " " << r.scans[i].stop_reason;
    worst_in = std::max(worst_in, pose_error(r.scans[i].pose_in, truth[i]).translation);
    worst_out = std::max(worst_out, pose_error(r.scans[i].pose_out, truth[i]).translation);
  }
  EXPECT_GT(worst_in, 0.15);
  EXPECT_LT(worst_out, 0.04);
}

TEST(Offline, FailedRegistrationIsReported) {
  WILN_SEEDED_RNG();
  OfflineOptions o;
  o.mapping = db_config();
  o.register_scans = true;
  auto scans = yard_scans(rng, 3, 1.0);
  scans[2].T_map_sensor = from_xyz_rpy(500, 500, 0, 0, 0, 0) * scans[2].T_map_sensor;  // far from the map
  try {
    build_map_offline(scans_from(scans), std::make_shared<InMemoryCellStorage>(), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scan 2"), std::string::npos) << e.what();
  }
  o.stop_on_failure = false;
  const auto r = build_map_offline(scans_from(scans), std::make_shared<InMemoryCellStorage>(), o);
  EXPECT_EQ(r.skipped, 1u);
  EXPECT_TRUE(r.scans[2].skipped);
}

// norlab_icp_mapper's own example: four real scans of a nearly static robot with its ICP-odometry poses.
TEST(Offline, NorlabIcpMapperScans) {
  WILN_REQUIRE_DATA("norlab_icp_mapper/scans");
  const auto dir = test::data_dir() / "norlab_icp_mapper";
  // trajectory.csv: sec, nanosec, frame, child, x, y, z, qx, qy, qz, qw, … (ROS Odometry, map ← base_link).
  std::map<std::string, Isometry3> poses;
  for (const auto& p : test::read_odometry_csv(dir / "trajectory.csv"))
    poses["cloud_" + p.sec + "_" + p.nanosec + ".vtk"] = p.pose;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir / "scans")) files.push_back(e.path());
  std::sort(files.begin(), files.end());  // cloud_<sec>_<nsec>: these four have the same second, 9-digit nsec
  std::vector<OfflineScan> scans;
  for (const auto& file : files) {
    const std::string name = file.filename().string();
    ASSERT_TRUE(poses.count(name)) << "no pose for " << name;
    OfflineScan s;
    s.cloud = io::read_cloud(file);
    s.T_map_sensor = poses[name];  // the lidar's extrinsic is not given: base_link stands for it (consistently)
    scans.push_back(std::move(s));
  }
  ASSERT_EQ(scans.size(), 4u);
  OfflineOptions o;
  o.mapping.reference.background = false;
  o.register_scans = true;
  const OfflineResult r = build_map_offline(scans_from(scans), std::make_shared<InMemoryCellStorage>(), o);
  ASSERT_EQ(r.scans.size(), 4u);
  for (std::size_t i = 1; i < 4; ++i) {
    ASSERT_TRUE(r.scans[i].registered) << r.scans[i].stop_reason;
    // A nearly static robot (≈ 1 cm between these scans): the corrections are centimetres.
    const PoseError e = pose_error(r.scans[i].pose_out, r.scans[i].pose_in);
    EXPECT_LT(e.translation, 0.10) << i;
    EXPECT_LT(e.rotation, 0.01) << i;
    EXPECT_GT(r.scans[i].overlap, 0.5) << i;
  }
  // Scans of one place: later scans add far fewer points than the first.
  EXPECT_LT(r.scans[3].inserted, r.scans[0].inserted / 3);
  EXPECT_GT(r.map_points, 10000);
}

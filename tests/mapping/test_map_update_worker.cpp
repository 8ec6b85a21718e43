// The map jobs of a teach run on a worker thread (mapping.background_update): the map they build must be the one
// the same calls build synchronously, bit for bit, and a failing job must be reported (never thrown) without losing
// the rest.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "synthetic_scans.hpp"
#include "test_support.hpp"
#include "wiln/mapping/map_update_worker.hpp"
#include "wiln/mapping/mapper.hpp"

using namespace wiln;
using namespace wiln::mapping;

namespace {

// Small cells and a short range, so that the drive loads and unloads cells (the voxel manager's worker runs too).
MappingConfig small_config() {
  MappingConfig c;
  c.input_filters.clear();
  c.sensor_range = 15.0;
  c.cell_size = 5.0;
  return c;
}

struct Job {
  enum Kind { Update, Localize, Checkpoint } kind;
  PointCloud scan;
  Isometry3 T;
};

// A drive through the yard: mostly updates, a sweep that does not enter the map now and then, checkpoints.
std::vector<Job> drive_jobs(std::mt19937_64& rng) {
  const test::Scene scene = test::yard_scene();
  test::ScanOptions so;
  so.azimuth_step_deg = 1.0;
  std::uniform_real_distribution<double> wobble(-0.05, 0.05);
  std::vector<Job> jobs;
  for (int i = 0; i < 40; ++i) {
    const Isometry3 T = test::pose_xyz_yaw(-14.0 + 0.7 * i + wobble(rng), 0.5 + wobble(rng), 1.0, 0.3 * wobble(rng));
    if (i % 7 == 3) {
      jobs.push_back({Job::Localize, {}, T});
      continue;
    }
    PointCloud scan = test::scan_scene(scene, T, rng, so);
    scan.stamp = 0.1 * i;
    jobs.push_back({Job::Update, std::move(scan), T});
    if (i % 10 == 9) jobs.push_back({Job::Checkpoint, {}, T});
  }
  return jobs;
}

// Every point and descriptor, bit for bit.
void expect_same_cloud(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 1000);
  EXPECT_TRUE(a.points() == b.points());
  ASSERT_EQ(a.descriptors().size(), b.descriptors().size());
  for (const auto& d : a.descriptors()) {
    const auto* other = b.find(d.name);
    ASSERT_NE(other, nullptr) << d.name;
    EXPECT_EQ(std::memcmp(d.data.data(), other->data.data(), sizeof(float) * d.data.size()), 0) << d.name;
  }
}

}  // namespace

TEST(MapUpdateWorker, BuildsTheMapTheSynchronousCallsBuild) {
  WILN_SEEDED_RNG();
  const auto jobs = drive_jobs(rng);
  const MappingConfig c = small_config();

  Mapper direct(c, std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
  std::int64_t admitted = 0, updates = 0;
  for (const auto& j : jobs) {
    if (j.kind == Job::Update) {
      admitted += direct.update(j.scan, j.T, 0.95).updated;
      ++updates;
    } else if (j.kind == Job::Localize) {
      direct.localize(j.T);
    } else {
      direct.checkpoint();
    }
  }

  for (const bool background : {true, false}) {
    SCOPED_TRACE(background ? "background" : "on the calling thread");
    Mapper mapper(c, std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
    MapUpdateWorker::Status status;
    std::uint64_t version_before_destruction = 0;
    {
      MapUpdateWorker worker(mapper, background);
      for (std::size_t k = 0; k < jobs.size(); ++k) {
        const auto& j = jobs[k];
        if (j.kind == Job::Update)
          worker.update(j.scan, j.T, 0.95);
        else if (j.kind == Job::Localize)
          worker.localize(j.T, 0.1 * static_cast<double>(k));
        else
          worker.checkpoint();
      }
      worker.drain();
      status = worker.status();
      version_before_destruction = mapper.map_version();
      // The last jobs are queued again and left to the destructor, which must wait for them.
      worker.localize(jobs.back().T, 99.0);
      worker.update(jobs.back().scan, jobs.back().T, 0.95);
    }
    EXPECT_EQ(status.completed, static_cast<std::int64_t>(jobs.size()));
    EXPECT_EQ(status.updates, updates);
    EXPECT_EQ(status.admitted, admitted);
    EXPECT_EQ(status.map_points, direct.local_points());
    EXPECT_EQ(status.loaded_cells, static_cast<std::int64_t>(direct.loaded_cells()));
    EXPECT_GT(status.last_update.total_ms, 0.0);
    // The destructor ran the two jobs queued last: the map changed again (the dynamic filter saw the scan once
    // more), and the maps still agree once the direct mapper does the same.
    EXPECT_GT(mapper.map_version(), version_before_destruction);
    direct.localize(jobs.back().T);
    direct.update(jobs.back().scan, jobs.back().T, 0.95);
    direct.sync();
    mapper.sync();
    expect_same_cloud(mapper.local_map_cloud(), direct.local_map_cloud());
  }
}

TEST(MapUpdateWorker, AFailingJobIsReportedOnceAndTheJobsAfterItRun) {
  WILN_SEEDED_RNG();
  const test::Scene scene = test::yard_scene();
  test::ScanOptions so;
  so.azimuth_step_deg = 2.0;
  const Isometry3 good = test::pose_xyz_yaw(0.0, 0.5, 1.0, 0.0);
  Isometry3 bad = good;
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  PointCloud scan = test::scan_scene(scene, good, rng, so);
  scan.stamp = 12.5;

  for (const bool background : {true, false}) {
    SCOPED_TRACE(background ? "background" : "on the calling thread");
    Mapper mapper(small_config(), std::make_shared<InMemoryCellStorage>(), MapMode::Teach);
    MapUpdateWorker worker(mapper, background);
    // Never thrown at the caller (who would lose the sweep in hand for another's failure).
    EXPECT_NO_THROW(worker.update(scan, bad, 1.0));
    EXPECT_NO_THROW(worker.update(scan, good, 1.0));
    EXPECT_NO_THROW(worker.localize(bad, 13.0));
    EXPECT_NO_THROW(worker.update(scan, bad, 1.0));
    worker.drain();
    const auto failure = worker.take_failure();
    ASSERT_TRUE(failure.has_value());
    EXPECT_NE(failure->find("map update of the sweep at t = 12.500 s"), std::string::npos) << *failure;
    EXPECT_NE(failure->find("T_map_sensor is not finite"), std::string::npos) << *failure;
    EXPECT_NE(failure->find("(and 2 later map jobs failed)"), std::string::npos) << *failure;
    EXPECT_FALSE(worker.take_failure().has_value());  // once
    // The good update between the failures ran; the failed ones are not updates.
    const auto st = worker.status();
    EXPECT_EQ(st.completed, 4);
    EXPECT_EQ(st.updates, 1);
    EXPECT_EQ(st.admitted, 1);
    EXPECT_GT(st.map_points, 100);
    EXPECT_EQ(st.map_points, mapper.local_points());
    // A failing voxel-manager job names itself.
    worker.localize(bad, 13.0);
    worker.drain();
    const auto second = worker.take_failure();
    ASSERT_TRUE(second.has_value());
    EXPECT_NE(second->find("voxel manager at the sweep at t = 13.000 s"), std::string::npos) << *second;
  }
}

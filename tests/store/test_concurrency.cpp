// Two readers while one writer works (issue 4): each reader has its own connection, never waits for the
// writer, and every state it sees is a committed one: each cell decodes to exactly what some write stored,
// a batch is seen whole or not at all, and a reader never goes back in time.
#include <gtest/gtest.h>

#include <atomic>
#include <set>
#include <thread>

#include "store_fixtures.hpp"
#include "test_support.hpp"
#include "wiln/store/cell_codec.hpp"
#include "wiln/store/map_database.hpp"
#include "writer_process.hpp"

using namespace wiln;
using namespace wiln::store;
using fixtures::keys_of_step;

namespace {

constexpr int kMinPoints = 200, kMaxPoints = 6000;

struct ReaderStats {
  int snapshots = 0, partial_snapshots = 0, empty_snapshots = 0, single_reads = 0;
  std::string failure;
};

// Reads snapshots until `done`, checking each against the schedule; records the first failure.
void reader_loop(const std::filesystem::path& file, std::uint64_t seed, std::int64_t total_steps,
                 const std::atomic<bool>& done, ReaderStats& st) {
  try {
    const MapDatabase db(file, MapDatabase::Access::ReadOnly);
    std::int64_t last_max = -1;
    std::size_t last_cells = 0;
    auto check_cell = [&](const CellKey& k, const PointCloud& c) -> std::int64_t {
      const auto tag = static_cast<std::uint32_t>(c.descriptor("tag")(0, 0));
      if (!bitwise_equal(c, fixtures::make_cell(seed, k, tag, fixtures::points_of(seed, k, tag, kMinPoints, kMaxPoints))))
        throw std::runtime_error("cell " + std::to_string(k.i) + " is not what step " + std::to_string(tag) + " wrote");
      return tag;
    };
    bool final_pass = false;
    while (!final_pass) {
      final_pass = done.load();
      {
        const MapDatabase::ReadSnapshot snap(db);
        std::map<CellKey, std::int64_t> seen;
        std::int64_t max_tag = -1;
        for (const CellKey& k : db.cell_keys("teach")) {
          const auto c = db.read_cell("teach", k);
          if (!c) throw std::runtime_error("a listed cell vanished inside a snapshot");
          seen[k] = check_cell(k, *c);
          max_tag = std::max(max_tag, seen[k]);
        }
        // Batch cells are never rewritten: a batch step seen in one of its cells must be seen in all four.
        for (const auto& [k, tag] : seen)
          if (fixtures::is_batch(tag))
            for (const CellKey& b : keys_of_step(tag))
              if (!seen.count(b) || seen[b] != tag)
                throw std::runtime_error("batch of step " + std::to_string(tag) + " seen half-written");
        // Every step up to the newest one seen has committed before it, so its cells must be there.
        for (std::int64_t s = 0; s <= max_tag; ++s)
          for (const CellKey& k : keys_of_step(s))
            if (!seen.count(k) || seen[k] < s)
              throw std::runtime_error("step " + std::to_string(max_tag) + " seen but earlier step " + std::to_string(s) +
                                       " missing");
        if (max_tag < last_max || seen.size() < last_cells) throw std::runtime_error("a reader went back in time");
        last_max = max_tag;
        last_cells = seen.size();
        ++st.snapshots;
        if (max_tag >= 0 && max_tag < total_steps - 1) ++st.partial_snapshots;
        if (max_tag < 0) ++st.empty_snapshots;
      }
      // Single reads without a snapshot (each its own transaction).
      for (const CellKey k : {CellKey{0, 0, 0}, CellKey{1, 0, 0}, CellKey{2, 3, 1}}) {
        if (const auto c = db.read_cell("teach", k)) {
          check_cell(k, *c);
          ++st.single_reads;
        }
      }
    }
    if (last_max != total_steps - 1) throw std::runtime_error("the last snapshot did not see the last step");
  } catch (const std::exception& e) {
    st.failure = e.what();
  }
}

void run_readers_against(const std::filesystem::path& file, std::uint64_t seed, std::int64_t steps,
                         const std::function<void()>& write_all) {
  std::atomic<bool> done{false};
  ReaderStats a, b;
  std::thread ra(reader_loop, file, seed, steps, std::cref(done), std::ref(a));
  std::thread rb(reader_loop, file, seed, steps, std::cref(done), std::ref(b));
  write_all();
  done = true;
  ra.join();
  rb.join();
  for (const ReaderStats* r : {&a, &b}) {
    EXPECT_EQ(r->failure, "");
    // The readers really overlapped the writer: several snapshots caught it mid-way.
    EXPECT_GE(r->partial_snapshots, 3) << "snapshots " << r->snapshots;
    EXPECT_GT(r->single_reads, 0);
  }
  std::printf("[ readers  ] snapshots %d / %d (mid-teach %d / %d, empty %d / %d)\n", a.snapshots, b.snapshots,
              a.partial_snapshots, b.partial_snapshots, a.empty_snapshots, b.empty_snapshots);
}

}  // namespace

TEST(Concurrency, TwoReaderThreadsWhileAWriterThreadWorks) {
  WILN_SEEDED_RNG();
  const std::uint64_t seed = rng();
  fixtures::TempDir dir;
  const auto file = dir / "teach.wiln";
  MapDatabase writer(file, MapDatabase::Access::ReadWrite);
  writer.create_map("teach", MapMetadata{});
  const std::int64_t steps = 150;
  run_readers_against(file, seed, steps, [&] {
    for (std::int64_t s = 0; s < steps; ++s) {
      const auto keys = keys_of_step(s);
      const auto tag = static_cast<std::uint32_t>(s);
      std::vector<PointCloud> clouds;
      for (const auto& k : keys)
        clouds.push_back(fixtures::make_cell(seed, k, tag, fixtures::points_of(seed, k, tag, kMinPoints, kMaxPoints)));
      std::vector<std::pair<CellKey, const PointCloud*>> batch;
      for (std::size_t n = 0; n < keys.size(); ++n) batch.push_back({keys[n], &clouds[n]});
      writer.write_cells("teach", batch);
    }
  });
}

TEST(Concurrency, TwoReaderThreadsWhileAWriterProcessWorks) {
  WILN_SEEDED_RNG();
  const std::uint64_t seed = rng();
  fixtures::TempDir dir;
  const auto file = dir / "teach.wiln";
  { MapDatabase(file, MapDatabase::Access::ReadWrite).create_map("teach", MapMetadata{}); }
  const std::int64_t steps = 150;
  run_readers_against(file, seed, steps, [&] {
    fixtures::WriterProcess w(file.string(), "teach", seed, 0, steps, kMinPoints, kMaxPoints, false);
    const int status = w.wait();
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "writer status " << status;
  });
}

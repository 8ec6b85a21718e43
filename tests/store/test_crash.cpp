// A teach killed with SIGKILL while writing cells (issue 4): the database opens, passes check(), and holds
// every cell whose write had returned before the kill, bit-exact; a batch (write_cells) is all or nothing.
//
// The writer is a separate process (store_writer.cpp) that reports each step before it starts and after it
// committed; it is killed at a random moment, several rounds in a row on the same file (so each round also
// opens a file left by a killed writer, with its write-ahead log still there).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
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

constexpr int kMinPoints = 2000, kMaxPoints = 30000;

struct Model {
  std::map<CellKey, std::uint32_t> tag;  // what the file must hold: key → step that last wrote it
  void apply(std::int64_t step) {
    for (const auto& k : keys_of_step(step)) tag[k] = static_cast<std::uint32_t>(step);
  }
};

// Verifies the file against the model after a kill; `unreported` is the step that may have committed without
// being reported (the kill fell between COMMIT and the report). Updates the model with what the file shows.
void verify_after_kill(const std::filesystem::path& file, std::uint64_t seed, Model& model, std::int64_t unreported) {
  const MapDatabase db(file, MapDatabase::Access::ReadOnly);
  const CheckReport r = db.check();
  ASSERT_TRUE(r.sound()) << "sqlite: " << r.sqlite_message << "; damaged cells " << r.damaged_cells.size()
                         << (r.damaged_cells.empty() ? "" : ": " + r.damaged_cells[0].problem);
  const auto u_keys = keys_of_step(unreported);
  const std::set<CellKey> u_set(u_keys.begin(), u_keys.end());
  int u_present = 0;
  std::map<CellKey, std::uint32_t> in_file;
  for (const CellKey& k : db.cell_keys("teach")) {
    const auto cell = db.read_cell("teach", k);
    ASSERT_TRUE(cell.has_value());
    const auto tag = static_cast<std::uint32_t>(cell->descriptor("tag")(0, 0));
    in_file[k] = tag;
    const int n = fixtures::points_of(seed, k, tag, kMinPoints, kMaxPoints);
    ASSERT_TRUE(bitwise_equal(*cell, fixtures::make_cell(seed, k, tag, n)))
        << "cell " << k.i << "," << k.j << "," << k.k << " tag " << tag << " is not what was written";
    if (tag == static_cast<std::uint32_t>(unreported) && u_set.count(k)) ++u_present;
  }
  // Every reported (committed) cell is there with the reported or the in-flight content.
  for (const auto& [k, tag] : model.tag) {
    ASSERT_TRUE(in_file.count(k)) << "committed cell " << k.i << "," << k.j << "," << k.k << " (step " << tag
                                  << ") is missing";
    const bool in_flight = u_set.count(k) && in_file[k] == static_cast<std::uint32_t>(unreported);
    ASSERT_TRUE(in_file[k] == tag || in_flight) << "cell " << k.i << " holds step " << in_file[k] << ", expected " << tag;
  }
  // All or nothing: the in-flight step is wholly present or wholly absent.
  ASSERT_TRUE(u_present == 0 || u_present == static_cast<int>(u_keys.size()))
      << "step " << unreported << " is half-written: " << u_present << " of " << u_keys.size() << " cells";
  if (u_present > 0) model.apply(unreported);
  // Nothing else: no cell from a step that never started.
  for (const auto& [k, tag] : in_file) ASSERT_TRUE(model.tag.count(k) && model.tag[k] == tag) << "unexpected cell " << k.i;
}

}  // namespace

TEST(Crash, SigkillDuringTeachLosesNoCommittedCell) {
  WILN_SEEDED_RNG();
  const std::uint64_t seed = rng();
  fixtures::TempDir dir;
  const auto file = dir / "teach.wiln";
  {
    MapDatabase db(file, MapDatabase::Access::ReadWrite);
    db.create_map("teach", MapMetadata{});
  }
  const char* env = std::getenv("WILN_STORE_KILL_ROUNDS");
  const int rounds = env ? std::max(1, std::atoi(env)) : 10;
  Model model;
  std::int64_t next = 0;
  int mid_write = 0, committed_total = 0, awaited_total = 0;
  for (int round = 0; round < rounds; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const bool full = round % 2 == 1;
    fixtures::WriterProcess w(file.string(), "teach", seed, next, 1000000, kMinPoints, kMaxPoints, full,
                              round % 3 == 0 ? 6 : 1);
    // Kill moment: after the writer has committed `awaited` steps (0: possibly while it opens the file), plus
    // a random fraction of 1.5 step durations, so that the kill falls anywhere in a step whatever the speed
    // of the machine (sanitizers, load).
    const int awaited = static_cast<int>(rng() % 5);
    awaited_total += awaited;
    std::vector<std::int64_t> values;
    auto last = std::chrono::steady_clock::now();
    double step_ms = 30;
    for (int commits = 0; commits < awaited;) {
      const auto v = w.next();
      if (!v) break;
      values.push_back(*v);
      if (*v >= 0) {
        ++commits;
        const auto now = std::chrono::steady_clock::now();
        step_ms = std::chrono::duration<double, std::milli>(now - last).count();
        last = now;
      }
    }
    std::this_thread::sleep_for(std::chrono::microseconds(static_cast<std::int64_t>(
        1000.0 * 1.5 * step_ms * std::uniform_real_distribution<double>(0, 1)(rng))));
    const int status = w.kill_now();
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "the writer ended on its own (status " << status << ") instead of being killed";
    for (const auto v : w.reported()) values.push_back(v);
    std::int64_t expect = next;
    bool started = false;
    for (const std::int64_t v : values) {
      if (v < 0) {
        ASSERT_EQ(-v - 1, expect) << "writer started step " << -v - 1 << " out of order";
        started = true;
      } else {
        ASSERT_EQ(v, expect) << "writer committed step " << v << " out of order";
        model.apply(v);
        ++expect;
        ++committed_total;
        started = false;
      }
    }
    if (started) ++mid_write;
    verify_after_kill(file, seed, model, expect);
    if (HasFatalFailure()) return;
    next = expect + 1;  // the in-flight step is settled by verify_after_kill either way
  }
  std::printf("[ crash    ] %d rounds, %d steps committed, %d kills during a write, %zu cells in the file\n", rounds,
              committed_total, mid_write, model.tag.size());
  EXPECT_GE(committed_total, awaited_total);  // the writer did write between kills
  EXPECT_GE(mid_write, rounds / 4);           // kills do hit writes in progress, not only the gaps between them
}

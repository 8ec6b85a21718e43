// Test helper (not installed): plays the teach's writer for the crash tests. Writes the deterministic
// schedule of store_fixtures.hpp into MAP of DB, step after step. On file descriptor FD it reports, as 8-byte
// integers, −(s+1) just before the write of step s starts and s once it has returned (its transaction
// committed). Runs until killed or until MAX_STEPS steps.
//   wiln_store_writer DB MAP SEED FIRST_STEP FD MAX_STEPS MIN_POINTS MAX_POINTS [normal|full [LEVEL]]
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "store_fixtures.hpp"
#include "wiln/store/map_database.hpp"

int main(int argc, char** argv) {
  if (argc < 9) {
    std::fprintf(stderr, "usage: %s DB MAP SEED FIRST_STEP FD MAX_STEPS MIN_POINTS MAX_POINTS [normal|full]\n", argv[0]);
    return 2;
  }
  using namespace wiln::store;
  try {
    const std::string map = argv[2];
    const std::uint64_t seed = std::strtoull(argv[3], nullptr, 10);
    const std::int64_t first = std::strtoll(argv[4], nullptr, 10);
    const int fd = std::atoi(argv[5]);
    const std::int64_t max_steps = std::strtoll(argv[6], nullptr, 10);
    const int lo = std::atoi(argv[7]), hi = std::atoi(argv[8]);
    StoreOptions opt;
    opt.synchronous_full = argc > 9 && std::string(argv[9]) == "full";
    if (argc > 10) opt.compression_level = std::atoi(argv[10]);
    auto report = [&](std::int64_t v) { return fd < 0 || ::write(fd, &v, sizeof v) == static_cast<ssize_t>(sizeof v); };
    MapDatabase db(argv[1], MapDatabase::Access::ReadWrite, opt);
    for (std::int64_t s = first; s < first + max_steps; ++s) {
      const auto keys = fixtures::keys_of_step(s);
      const auto tag = static_cast<std::uint32_t>(s);
      std::vector<wiln::PointCloud> clouds;
      for (const auto& k : keys) clouds.push_back(fixtures::make_cell(seed, k, tag, fixtures::points_of(seed, k, tag, lo, hi)));
      if (!report(-(s + 1))) return 3;
      if (keys.size() == 1) {
        db.write_cell(map, keys[0], clouds[0]);
      } else {
        std::vector<std::pair<CellKey, const wiln::PointCloud*>> batch;
        for (std::size_t n = 0; n < keys.size(); ++n) batch.push_back({keys[n], &clouds[n]});
        db.write_cells(map, batch);
      }
      if (!report(s)) return 3;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wiln_store_writer: %s\n", e.what());
    return 1;
  }
  return 0;
}

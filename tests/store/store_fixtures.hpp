#pragma once
// Deterministic map cells and a deterministic write schedule shared by the store tests, the crash-test writer
// (store_writer.cpp) and the CLI tests: a cell's content is a pure function of (seed, key, tag), so a
// reader can regenerate what a writer committed and compare bit for bit.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "wiln/core/point_cloud.hpp"
#include "wiln/core/reference_path.hpp"
#include "wiln/store/map_database.hpp"

namespace wiln::store::fixtures {

inline std::uint64_t mix(std::uint64_t x) {  // splitmix64 finaliser
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

inline std::uint64_t cell_seed(std::uint64_t seed, const CellKey& k, std::uint32_t tag) {
  std::uint64_t h = mix(seed);
  h = mix(h ^ static_cast<std::uint32_t>(k.i));
  h = mix(h ^ static_cast<std::uint32_t>(k.j));
  h = mix(h ^ static_cast<std::uint32_t>(k.k));
  return mix(h ^ tag);
}

inline float float_bits(std::uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

// A v_s-sized cell of `points` map points inside the cell's box, with unit normals (direction), a dynamic
// probability, and a "tag" descriptor holding `tag` (exact in a float up to 2^24). Values that a lossy or
// canonicalising store would change are planted on purpose: −0, a quiet NaN with a payload and a denormal
// in the descriptors, −0 in a position.
inline PointCloud make_cell(std::uint64_t seed, const CellKey& key, std::uint32_t tag, int points, double v_s = 20.0) {
  std::mt19937_64 rng(cell_seed(seed, key, tag));
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  PointCloud c(points);
  c.add_descriptor(descriptor::kNormals, 3, 0.0f, true);
  c.add_descriptor(descriptor::kProbabilityDynamic, 1);
  c.add_descriptor("tag", 1, static_cast<float>(tag));
  auto& P = c.points();
  auto& N = c.descriptor(descriptor::kNormals);
  auto& p = c.descriptor(descriptor::kProbabilityDynamic);
  const float x0 = static_cast<float>(key.i * v_s), y0 = static_cast<float>(key.j * v_s),
              z0 = static_cast<float>(key.k * v_s);
  for (int n = 0; n < points; ++n) {
    // Ground-like: smooth height field plus trunks, as a forest cell is (compression depends on it).
    const float x = x0 + static_cast<float>(v_s) * u(rng), y = y0 + static_cast<float>(v_s) * u(rng);
    const float z = z0 + static_cast<float>(v_s) * (0.3f + 0.05f * std::sin(0.3f * x) * std::cos(0.2f * y)) +
                    (n % 5 == 0 ? static_cast<float>(v_s) * 0.4f * u(rng) : 0.02f * g(rng));
    P.col(n) << x, y, std::min(z, z0 + static_cast<float>(v_s) * 0.999f);
    const float nx = g(rng) * 0.1f, ny = g(rng) * 0.1f, inv = 1.0f / std::sqrt(nx * nx + ny * ny + 1.0f);
    N(0, n) = nx * inv;
    N(1, n) = ny * inv;
    N(2, n) = inv;
    p(0, n) = (n % 3 == 0) ? 0.6f : u(rng);
  }
  if (points > 3) {
    N(0, 0) = -0.0f;
    p(0, 1) = float_bits(0x7fc00123u);  // NaN with payload
    p(0, 2) = float_bits(0x00000001u);  // smallest denormal
    if (key.i == 0) P(0, 3) = -0.0f;
  }
  return c;
}

// Crash-test schedule: step s writes either one cell (a new one, or every third single step rewrites the cell
// of step s−6) or, when s % 3 == 2, a batch of 4 new cells in one write_cells transaction.
inline std::vector<CellKey> keys_of_step(std::int64_t s) {
  const auto i = static_cast<std::int32_t>(s);
  if (s % 3 == 2) return {{i, 0, 1}, {i, 1, 1}, {i, 2, 1}, {i, 3, 1}};
  if (s % 3 == 0 && s >= 6) return keys_of_step(s - 6);
  return {{i, 0, 0}};
}
inline bool is_batch(std::int64_t s) { return s % 3 == 2; }
inline int points_of(std::uint64_t seed, const CellKey& k, std::uint32_t tag, int lo, int hi) {
  return lo + static_cast<int>(cell_seed(seed ^ 0x5eed, k, tag) % static_cast<std::uint64_t>(hi - lo + 1));
}

// A reference trajectory with segments and both directions; rotations from Euler angles include −0 entries.
inline ReferenceTrajectory make_trajectory(std::uint64_t seed, int poses) {
  std::mt19937_64 rng(mix(seed));
  std::normal_distribution<double> g(0.0, 1.0);
  ReferenceTrajectory t;
  double x = 0, y = 0, yaw = 0, time = 1.7e9;
  std::int32_t seg = 0, dir = 1;
  for (int n = 0; n < poses; ++n) {
    if (n > 0 && n % 97 == 0) {
      ++seg;
      dir = -dir;
    }
    yaw += 0.01 * g(rng);
    x += dir * 0.05 * std::cos(yaw);
    y += dir * 0.05 * std::sin(yaw);
    time += 0.1 + 0.01 * std::abs(g(rng));
    ReferencePose p;
    p.t = time;
    p.pose = (n == 0) ? from_xyz_rpy(0, 0, 0, 0, 0, 0) : from_xyz_rpy(x, y, 0.01 * g(rng), 0.01 * g(rng), 0.0, yaw);
    if (n == 0) p.pose.translation().x() = -0.0;
    p.segment = seg;
    p.direction = dir;
    t.push_back(p);
  }
  return t;
}

inline bool bit_equal(const ReferenceTrajectory& a, const ReferenceTrajectory& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t n = 0; n < a.size(); ++n) {
    if (std::memcmp(&a[n].t, &b[n].t, sizeof(double)) != 0 || a[n].segment != b[n].segment ||
        a[n].direction != b[n].direction ||
        std::memcmp(a[n].pose.matrix().data(), b[n].pose.matrix().data(), 16 * sizeof(double)) != 0)
      return false;
  }
  return true;
}

}  // namespace wiln::store::fixtures

#include <sqlite3.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <stdexcept>

namespace wiln::store::fixtures {

// A fresh directory under the system temp dir, removed with its content at the end of the test.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("wiln_store_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Raw SQL on a file, bypassing wiln (to damage, forge or inspect databases). Throws on error.
inline void raw_exec(const std::filesystem::path& file, const std::string& sql) {
  sqlite3* db = nullptr;
  if (sqlite3_open(file.c_str(), &db) != SQLITE_OK) {
    sqlite3_close(db);
    throw std::runtime_error("raw_exec: cannot open " + file.string());
  }
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  const std::string msg = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(db);
  if (rc != SQLITE_OK) throw std::runtime_error("raw_exec: " + msg + " in: " + sql);
}

// Replaces the blob of one cell with `edit(blob)` through raw SQLite.
template <class Edit>
void raw_edit_blob(const std::filesystem::path& file, const std::string& map, const CellKey& k, Edit edit) {
  sqlite3* db = nullptr;
  if (sqlite3_open(file.c_str(), &db) != SQLITE_OK) throw std::runtime_error("raw_edit_blob: cannot open");
  const std::string where = " WHERE map_id = (SELECT id FROM maps WHERE name = ?1) AND i = ?2 AND j = ?3 AND k = ?4";
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, ("SELECT blob FROM cells" + where).c_str(), -1, &s, nullptr);
  sqlite3_bind_text(s, 1, map.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int(s, 2, k.i);
  sqlite3_bind_int(s, 3, k.j);
  sqlite3_bind_int(s, 4, k.k);
  if (sqlite3_step(s) != SQLITE_ROW) {
    sqlite3_finalize(s);
    sqlite3_close(db);
    throw std::runtime_error("raw_edit_blob: no such cell");
  }
  const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(s, 0));
  std::vector<std::uint8_t> blob(p, p + sqlite3_column_bytes(s, 0));
  sqlite3_finalize(s);
  edit(blob);
  sqlite3_prepare_v2(db, ("UPDATE cells SET blob = ?5" + where).c_str(), -1, &s, nullptr);
  sqlite3_bind_text(s, 1, map.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int(s, 2, k.i);
  sqlite3_bind_int(s, 3, k.j);
  sqlite3_bind_int(s, 4, k.k);
  sqlite3_bind_blob(s, 5, blob.data(), static_cast<int>(blob.size()), SQLITE_TRANSIENT);
  const int rc = sqlite3_step(s);
  sqlite3_finalize(s);
  sqlite3_close(db);
  if (rc != SQLITE_DONE) throw std::runtime_error("raw_edit_blob: update failed");
}

}  // namespace wiln::store::fixtures

// Map database benchmarks (docs/store.md): cell blob encode/decode throughput and compression ratio per zlib
// level and shuffle flag, committed cell writes per synchronous mode, cell reads, global-map loading, and
// database bytes per million map points.
//
// The cell: a 20 m cell of real lidar points, the small_gicp pair (../shared/data/small_gicp, two outdoor
// scans merged in the target frame) shifted so that the sensor sits at the cell's centre, cut to 50 000
// points, with surface normals computed as the mapping does (n_n = 15). Two layouts:
//   "brief"   xyz + normals + probability_dynamic (7 floats, 28 B/point raw);
//   "mapping" what wiln::mapping stores: + normal_valid, observation_direction, knn_radius (12 floats).
// probability_dynamic: 70 % of the points at the prior 0.6 (never seen through), 30 % updated (uniform) — an
// assumption about a teach map, stated in docs/store.md.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "wiln/core/io/io.hpp"
#include "wiln/registration/kdtree.hpp"
#include "wiln/registration/surface_normals.hpp"
#include "wiln/store/cell_codec.hpp"
#include "wiln/store/global_map.hpp"
#include "wiln/store/map_database.hpp"

using namespace wiln;
using namespace wiln::store;

namespace {

constexpr Eigen::Index kCellPoints = 50000;
constexpr float kCell = 20.0f;

std::filesystem::path data_dir() {
  if (const char* d = std::getenv("WILN_DATA_DIR")) return d;
  return std::filesystem::path(WILN_SOURCE_DIR).parent_path() / "shared" / "data";
}

struct Cells {
  PointCloud brief, mapping;
  bool ok = false;
  std::string why;
};

const Cells& cells() {
  static Cells c = [] {
    Cells out;
    const auto dir = data_dir() / "small_gicp";
    if (!std::filesystem::exists(dir / "source.ply")) {
      out.why = "small_gicp data not found (set WILN_DATA_DIR)";
      return out;
    }
    PointCloud merged = io::read_cloud(dir / "target.ply");
    PointCloud source = io::read_cloud(dir / "source.ply");
    source.transform(read_matrix_file((dir / "T_target_source.txt").string()));
    merged.append(source);
    // The cell around the sensor: x, y ∈ [−10, 10) m, z ∈ [−5, 15) m (sensor at the centre of the cell).
    std::vector<Eigen::Index> inside;
    for (Eigen::Index n = 0; n < merged.size(); ++n) {
      const auto p = merged.point(n);
      if (std::abs(p.x()) < kCell / 2 && std::abs(p.y()) < kCell / 2 && p.z() >= -5 && p.z() < 15) inside.push_back(n);
    }
    std::mt19937_64 rng(1);
    std::shuffle(inside.begin(), inside.end(), rng);
    if (static_cast<Eigen::Index>(inside.size()) > kCellPoints) inside.resize(kCellPoints);
    std::sort(inside.begin(), inside.end());  // scan order, as points enter a map
    PointCloud cell = merged.select(inside);
    for (const auto& d : std::vector<Descriptor>(cell.descriptors())) cell.remove_descriptor(d.name);
    const registration::KdTree tree(cell.points());
    registration::compute_surface_normals(cell, tree, {});
    const Eigen::Index n = cell.size();
    // Scan-order points with their own normals: the "mapping" layout.
    {
      out.mapping = cell;
      auto& p = out.mapping.add_descriptor(descriptor::kProbabilityDynamic, 1);
      std::uniform_real_distribution<float> u(0.0f, 1.0f);
      for (Eigen::Index k = 0; k < n; ++k) p(0, k) = u(rng) < 0.7f ? 0.6f : u(rng);
      auto& v = out.mapping.add_descriptor(descriptor::kObservationDirection, 3, 0.0f, true);
      for (Eigen::Index k = 0; k < n; ++k) {
        const auto q = out.mapping.point(k);
        const float inv = -1.0f / std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z());
        v(0, k) = q.x() * inv;
        v(1, k) = q.y() * inv;
        v(2, k) = q.z() * inv;
      }
      auto& r = out.mapping.add_descriptor("knn_radius", 1);
      std::vector<std::uint32_t> idx(15);
      std::vector<float> d2(15);
      for (Eigen::Index k = 0; k < n; ++k) {
        const int got = tree.knn(out.mapping.point(k).data(), 15, 10.0f, 0.0f, idx.data(), d2.data());
        r(0, k) = got > 0 ? std::sqrt(d2[static_cast<std::size_t>(got - 1)]) : 0.0f;
      }
    }
    out.brief = PointCloud(cell.points());
    out.brief.add_descriptor(descriptor::kNormals, 3, 0.0f, true) = out.mapping.descriptor(descriptor::kNormals);
    out.brief.add_descriptor(descriptor::kProbabilityDynamic, 1) = out.mapping.descriptor(descriptor::kProbabilityDynamic);
    out.ok = true;
    return out;
  }();
  return c;
}

const PointCloud& cell_of(int layout) { return layout == 0 ? cells().brief : cells().mapping; }
double raw_bytes(const PointCloud& c) {
  double floats = 3;
  for (const auto& d : c.descriptors()) floats += d.dim();
  return 4.0 * floats * static_cast<double>(c.size());
}

// Args: layout (0 brief, 1 mapping), zlib level, shuffle.
void BM_EncodeCell(benchmark::State& state) {
  if (!cells().ok) return state.SkipWithError(cells().why.c_str());
  const PointCloud& c = cell_of(static_cast<int>(state.range(0)));
  const CellCodecOptions o{static_cast<int>(state.range(1)), state.range(2) != 0};
  std::size_t bytes = 0;
  for (auto _ : state) {
    auto blob = encode_cell(c, o);
    bytes = blob.size();
    benchmark::DoNotOptimize(blob.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(raw_bytes(c) * static_cast<double>(state.iterations())));
  state.counters["points"] = static_cast<double>(c.size());
  state.counters["ratio"] = raw_bytes(c) / static_cast<double>(bytes);
  state.counters["B_per_point"] = static_cast<double>(bytes) / static_cast<double>(c.size());
}

void BM_DecodeCell(benchmark::State& state) {
  if (!cells().ok) return state.SkipWithError(cells().why.c_str());
  const PointCloud& c = cell_of(static_cast<int>(state.range(0)));
  const auto blob = encode_cell(c, {static_cast<int>(state.range(1)), state.range(2) != 0});
  for (auto _ : state) {
    PointCloud back = decode_cell(blob);
    benchmark::DoNotOptimize(back.points().data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(raw_bytes(c) * static_cast<double>(state.iterations())));
  state.counters["ratio"] = raw_bytes(c) / static_cast<double>(blob.size());
}

std::filesystem::path bench_file(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("wiln_bench_store_" + std::to_string(::getpid()) + "_" + name);
  for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(p.string() + s);
  return p;
}

// One committed write_cell per iteration (encode + transaction + fsync per mode); Time = ms per cell.
// Args: layout, synchronous (0 normal, 1 full), zlib level.
void BM_WriteCell(benchmark::State& state) {
  if (!cells().ok) return state.SkipWithError(cells().why.c_str());
  const PointCloud& c = cell_of(static_cast<int>(state.range(0)));
  const auto file = bench_file("write.wiln");
  std::int64_t points = 0;
  {
    StoreOptions o;
    o.synchronous_full = state.range(1) != 0;
    o.compression_level = static_cast<int>(state.range(2));
    MapDatabase db(file, MapDatabase::Access::ReadWrite, o);
    db.create_map("bench", MapMetadata{});
    std::int32_t i = 0;
    for (auto _ : state) {
      db.write_cell("bench", {i++, 0, 0}, c);
      points += c.size();
    }
  }
  const double size = static_cast<double>(std::filesystem::file_size(file));  // after the closing checkpoint
  state.SetBytesProcessed(static_cast<std::int64_t>(raw_bytes(c) * static_cast<double>(state.iterations())));
  state.counters["db_MB_per_Mpoint"] = size / 1e6 / (static_cast<double>(points) / 1e6);
  std::filesystem::remove(file);
}

// Random cell reads (SQLite read + decode + checks) from a file of 32 cells; Time = ms per cell. Args: layout.
void BM_ReadCell(benchmark::State& state) {
  if (!cells().ok) return state.SkipWithError(cells().why.c_str());
  const PointCloud& c = cell_of(static_cast<int>(state.range(0)));
  const auto file = bench_file("read.wiln");
  {
    MapDatabase db(file, MapDatabase::Access::ReadWrite);
    db.create_map("bench", MapMetadata{});
    std::vector<std::pair<CellKey, const PointCloud*>> batch;
    for (std::int32_t i = 0; i < 32; ++i) batch.push_back({{i, 0, 0}, &c});
    db.write_cells("bench", batch);
  }
  const MapDatabase db(file, MapDatabase::Access::ReadOnly);
  std::mt19937 rng(3);
  for (auto _ : state) {
    auto cell = db.read_cell("bench", {static_cast<std::int32_t>(rng() % 32), 0, 0});
    benchmark::DoNotOptimize(cell->points().data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(raw_bytes(c) * static_cast<double>(state.iterations())));
  std::filesystem::remove(file);
}

// One write_cells transaction of 8 cells (a slab unloaded by the voxel manager): encoding runs in parallel.
void BM_WriteSlab(benchmark::State& state) {
  if (!cells().ok) return state.SkipWithError(cells().why.c_str());
  const PointCloud& c = cell_of(1);
  const auto file = bench_file("slab.wiln");
  {
    MapDatabase db(file, MapDatabase::Access::ReadWrite);
    db.create_map("bench", MapMetadata{});
    std::int32_t j = 0;
    for (auto _ : state) {
      std::vector<std::pair<CellKey, const PointCloud*>> batch;
      for (std::int32_t i = 0; i < 8; ++i) batch.push_back({{i, j, 0}, &c});
      ++j;
      db.write_cells("bench", batch);
    }
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(8 * raw_bytes(c) * static_cast<double>(state.iterations())));
  std::filesystem::remove(file);
}

// load_global_map of 16 cells (what `wiln map export` and the repeat's initial load do).
void BM_LoadGlobalMap(benchmark::State& state) {
  if (!cells().ok) return state.SkipWithError(cells().why.c_str());
  const PointCloud& c = cell_of(1);
  const auto file = bench_file("global.wiln");
  {
    MapDatabase db(file, MapDatabase::Access::ReadWrite);
    db.create_map("bench", MapMetadata{});
    std::vector<std::pair<CellKey, const PointCloud*>> batch;
    for (std::int32_t i = 0; i < 16; ++i) batch.push_back({{i % 4, i / 4, 0}, &c});
    db.write_cells("bench", batch);
  }
  const MapDatabase db(file, MapDatabase::Access::ReadOnly);
  for (auto _ : state) {
    PointCloud g = load_global_map(db, "bench");
    benchmark::DoNotOptimize(g.points().data());
  }
  state.SetItemsProcessed(16 * c.size() * static_cast<std::int64_t>(state.iterations()));
  std::filesystem::remove(file);
}

}  // namespace

BENCHMARK(BM_EncodeCell)
    ->ArgsProduct({{0, 1}, {1, 6}, {1}})
    ->Args({0, 6, 0})
    ->Args({1, 6, 0})
    ->Args({0, 9, 1})
    ->Args({0, 0, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DecodeCell)->Args({0, 6, 1})->Args({1, 6, 1})->Args({0, 1, 1})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteCell)
    ->ArgsProduct({{0, 1}, {0, 1}, {1}})
    ->Args({0, 1, 6})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ReadCell)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WriteSlab)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LoadGlobalMap)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();

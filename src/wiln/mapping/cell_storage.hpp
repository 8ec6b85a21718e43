#pragma once
// Where cells live when they are not in RAM: the nonlocal map 𝒢𝒬_DB (report §3.3). The voxel manager talks to
// an abstract CellStorage from its worker thread only, so an implementation needs no locking of its own unless
// someone else shares it: the in-memory one (tests) does lock, the database one (database_cell_storage.hpp)
// owns its own SQLite connection.
#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "wiln/core/point_cloud.hpp"
#include "wiln/mapping/local_map.hpp"

namespace wiln::mapping {

class CellStorage {
 public:
  virtual ~CellStorage() = default;
  virtual bool writable() const = 0;
  virtual std::vector<CellKey> keys() = 0;                      // every stored cell
  virtual std::optional<PointCloud> read(const CellKey& key) = 0;  // throws wiln::Error when damaged
  // One atomic batch: all cells are written or none. An empty cloud erases its cell.
  virtual void write(const std::vector<std::pair<CellKey, const PointCloud*>>& cells) = 0;
  virtual std::string describe() const = 0;  // for messages ("map 'forest' in /data/maps.db")
};

// RAM-backed, for tests and for maps that need no persistence. Thread-safe. Counts reads and writes.
class InMemoryCellStorage : public CellStorage {
 public:
  explicit InMemoryCellStorage(bool writable = true) : writable_(writable) {}
  bool writable() const override { return writable_; }
  std::vector<CellKey> keys() override;
  std::optional<PointCloud> read(const CellKey& key) override;
  void write(const std::vector<std::pair<CellKey, const PointCloud*>>& cells) override;
  std::string describe() const override { return "in-memory cell storage"; }

  std::int64_t reads() const;
  std::int64_t writes() const;     // cells written (erasures included)
  std::int64_t points() const;     // stored points
  std::map<CellKey, PointCloud> contents() const;
  void set_writable(bool w) { writable_ = w; }

 private:
  mutable std::mutex mutex_;
  std::atomic<bool> writable_;
  std::map<CellKey, PointCloud> cells_;
  std::int64_t reads_ = 0, writes_ = 0;
};

}  // namespace wiln::mapping

#pragma once
// The map database as the voxel manager's CellStorage: one named map of a store::MapDatabase file, through a
// connection of its own (the voxel manager uses its storage from its worker thread only; SQLite connections
// must not be shared between threads). Writes of one batch are one transaction.
#include <filesystem>
#include <memory>
#include <string>

#include "wiln/mapping/cell_storage.hpp"
#include "wiln/store/map_database.hpp"

namespace wiln::mapping {

class DatabaseCellStorage : public CellStorage {
 public:
  // The map must exist (store::MapDatabase::create_map). Throws wiln::Error naming the file and the map.
  // `options`: the `store:` section (compression, synchronous, busy timeout).
  DatabaseCellStorage(const std::filesystem::path& file, const std::string& map, bool writable,
                      const store::StoreOptions& options = {});
  bool writable() const override { return writable_; }
  std::vector<CellKey> keys() override;
  std::optional<PointCloud> read(const CellKey& key) override;
  void write(const std::vector<std::pair<CellKey, const PointCloud*>>& cells) override;
  std::string describe() const override;

 private:
  // The map is pinned by id when the storage is opened: a map replaced (or removed) meanwhile is an error naming
  // it, never a silent switch to another map's cells in another frame halfway through a repeat.
  void check_same_map() const;
  std::filesystem::path file_;
  std::string map_;
  bool writable_;
  std::unique_ptr<store::MapDatabase> db_;
  std::int64_t id_ = 0;
};

}  // namespace wiln::mapping

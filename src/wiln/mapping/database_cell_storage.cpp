#include "wiln/mapping/database_cell_storage.hpp"

#include "wiln/core/error.hpp"

namespace wiln::mapping {

DatabaseCellStorage::DatabaseCellStorage(const std::filesystem::path& file, const std::string& map, bool writable,
                                         const store::StoreOptions& options)
    : file_(file), map_(map), writable_(writable) {
  db_ = std::make_unique<store::MapDatabase>(
      file, writable ? store::MapDatabase::Access::ReadWrite : store::MapDatabase::Access::ReadOnly, options);
  (void)db_->info(map);  // throws, listing the maps there are, when `map` is not one of them
  id_ = db_->map_id(map);
}

void DatabaseCellStorage::check_same_map() const {
  const auto id = db_->find_map_id(map_);
  if (id == id_) return;
  throw Error(describe() + (id ? " was replaced by another map of that name" : " was removed") +
              " while in use (a teach or `map build` with --replace, or `map remove`): its cells can no longer be "
              "read; start again with the map as it is now");
}

std::vector<CellKey> DatabaseCellStorage::keys() {
  const store::MapDatabase::ReadSnapshot snapshot(*db_);  // the check and the read see one state of the file
  check_same_map();
  return db_->cell_keys(map_);
}

std::optional<PointCloud> DatabaseCellStorage::read(const CellKey& key) {
  const store::MapDatabase::ReadSnapshot snapshot(*db_);
  check_same_map();
  return db_->read_cell(map_, key);
}

void DatabaseCellStorage::write(const std::vector<std::pair<CellKey, const PointCloud*>>& cells) {
  if (!writable_) throw Error(describe() + ": opened read-only, cannot write cells");
  db_->write_cells(map_, cells, id_);  // never into a map that replaced ours meanwhile
}

std::string DatabaseCellStorage::describe() const { return "map '" + map_ + "' in " + file_.string(); }

}  // namespace wiln::mapping

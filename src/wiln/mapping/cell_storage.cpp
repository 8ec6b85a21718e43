#include "wiln/mapping/cell_storage.hpp"

#include "wiln/core/error.hpp"

namespace wiln::mapping {

std::vector<CellKey> InMemoryCellStorage::keys() {
  std::lock_guard lock(mutex_);
  std::vector<CellKey> k;
  k.reserve(cells_.size());
  for (const auto& kv : cells_) k.push_back(kv.first);
  return k;
}

std::optional<PointCloud> InMemoryCellStorage::read(const CellKey& key) {
  std::lock_guard lock(mutex_);
  ++reads_;
  const auto it = cells_.find(key);
  if (it == cells_.end()) return std::nullopt;
  return it->second;
}

void InMemoryCellStorage::write(const std::vector<std::pair<CellKey, const PointCloud*>>& cells) {
  std::lock_guard lock(mutex_);
  if (!writable_) throw Error("in-memory cell storage is read-only");
  for (const auto& [key, cloud] : cells) {
    if (!cloud) throw Error("cell storage: null cloud in a write batch");
    ++writes_;
    if (cloud->empty())
      cells_.erase(key);
    else
      cells_[key] = *cloud;
  }
}

std::int64_t InMemoryCellStorage::reads() const {
  std::lock_guard lock(mutex_);
  return reads_;
}
std::int64_t InMemoryCellStorage::writes() const {
  std::lock_guard lock(mutex_);
  return writes_;
}
std::int64_t InMemoryCellStorage::points() const {
  std::lock_guard lock(mutex_);
  std::int64_t n = 0;
  for (const auto& kv : cells_) n += kv.second.size();
  return n;
}
std::map<CellKey, PointCloud> InMemoryCellStorage::contents() const {
  std::lock_guard lock(mutex_);
  return cells_;
}

}  // namespace wiln::mapping

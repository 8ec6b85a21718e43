#include "wiln/mapping/offline.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include "wiln/core/error.hpp"
#include "wiln/mapping/database_cell_storage.hpp"

namespace wiln::mapping {

ScanSource scans_from(std::vector<OfflineScan> scans) {
  auto data = std::make_shared<std::vector<OfflineScan>>(std::move(scans));
  auto next = std::make_shared<std::size_t>(0);
  return [data, next]() -> std::optional<OfflineScan> {
    if (*next >= data->size()) return std::nullopt;
    return std::move((*data)[(*next)++]);
  };
}

OfflineResult build_map_offline(const ScanSource& source, std::shared_ptr<CellStorage> storage,
                                const OfflineOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  if (!source) throw Error("build_map_offline: no scan source");
  if (!storage || !storage->writable()) throw Error("build_map_offline: the cell storage must be writable");
  OfflineResult result;
  Mapper mapper(o.mapping, storage, MapMode::Teach);
  std::optional<registration::Icp> icp;
  if (o.register_scans) icp.emplace(o.icp);
  Isometry3 correction = Isometry3::Identity();  // refined · given⁻¹ of the last registered scan
  std::size_t index = 0;
  while (std::optional<OfflineScan> scan = source()) {
    OfflineScanResult r;
    r.index = index;
    r.pose_in = scan->T_map_sensor;
    if (!r.pose_in.matrix().allFinite())
      throw Error("build_map_offline: scan " + std::to_string(index) + " has a non-finite pose");
    r.pose_out = correction * r.pose_in;
    std::optional<double> overlap;
    if (icp) {
      const auto ref = mapper.reference(o.reference_max_age);
      if (ref) {  // the first scan starts the map at its given pose
        const auto tr = Clock::now();
        icp->set_reference(ref);
        const registration::IcpResult res = icp->register_reading(scan->cloud, r.pose_out);
        r.registration_ms = std::chrono::duration<double, std::milli>(Clock::now() - tr).count();
        r.stop_reason = registration::to_string(res.stop_reason);
        r.residual = res.residual;
        r.overlap = res.overlap;
        r.iterations = res.iterations;
        if (!res.usable()) {
          if (o.stop_on_failure) {
            std::ostringstream os;
            os << "build_map_offline: registering scan " << index << " failed (" << r.stop_reason
               << "): " << res.message;
            throw Error(os.str());
          }
          r.skipped = true;
          ++result.skipped;
          result.scans.push_back(r);
          ++index;
          if (o.progress) o.progress(index);
          continue;
        }
        r.registered = true;
        r.pose_out = res.transform;
        correction = r.pose_out * r.pose_in.inverse();
        overlap = res.overlap;
      }
    }
    const MapUpdateStats st = mapper.update(scan->cloud, r.pose_out, overlap);
    r.inserted = st.inserted;
    r.removed = st.removed;
    r.update_ms = st.total_ms;
    result.scans.push_back(r);
    ++index;
    if (o.progress) o.progress(index);
  }
  mapper.flush();
  const PointCloud global = mapper.global_map();
  result.map_points = global.size();
  result.cells = static_cast<std::int64_t>(storage->keys().size());
  result.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return result;
}

OfflineResult build_map_offline(const ScanSource& scans, const std::filesystem::path& db, const std::string& name,
                                const store::MapMetadata& metadata, const OfflineOptions& options, bool replace,
                                const CompleteMap& complete) {
  if (std::abs(metadata.cell_size - options.mapping.cell_size) > 1e-9) {
    std::ostringstream os;
    os << "build_map_offline: the map's cell size (" << metadata.cell_size << " m) differs from mapping.cell_size ("
       << options.mapping.cell_size << " m)";
    throw Error(os.str());
  }
  // A replacement is built under a staging name and takes the old map's place only when complete: a build that
  // fails (an unreadable scan, a registration that diverges, an interruption) leaves the old map as it was.
  std::string building;
  {
    store::MapDatabase database(db, store::MapDatabase::Access::ReadWrite, options.store);
    building = database.name_to_build(name, replace);
    database.create_map(building, metadata, /*replace=*/building != name);
  }
  OfflineResult result =
      build_map_offline(scans, std::make_shared<DatabaseCellStorage>(db, building, true, options.store), options);
  store::MapDatabase database(db, store::MapDatabase::Access::ReadWrite, options.store);
  if (complete) complete(database, building, result);
  if (building != name) database.rename_map(building, name, /*replace=*/true);
  return result;
}

}  // namespace wiln::mapping

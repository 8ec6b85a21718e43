#pragma once
// The repeat side's view of the map (report §3.4): the voxel manager keeps the cells around the sensor in RAM
// (loading them from the database off the hot path) and hands ICP the local map as a prepared reference.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "wiln/core/transform.hpp"
#include "wiln/registration/reference.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

namespace wiln::teach_repeat {

class LocalMapSource {
 public:
  virtual ~LocalMapSource() = default;
  // The reference for a sweep taken at `sensor` (T_𝒢ℒ, predicted); null when no map is loaded near it.
  virtual std::shared_ptr<const registration::Reference> reference_at(const Isometry3& sensor) = 0;
  virtual std::int64_t local_points() const = 0;
  virtual std::int64_t loaded_cells() const = 0;
};

// Read-only: repeat never changes the map.
std::unique_ptr<LocalMapSource> open_repeat_map(const PipelineConfig& config, const std::filesystem::path& db,
                                                const std::string& name);

}  // namespace wiln::teach_repeat

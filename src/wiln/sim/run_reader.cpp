#include "wiln/sim/run_reader.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "wiln/core/error.hpp"

namespace wiln::sim {

RunManifest read_run_manifest(const std::filesystem::path& run) {
  const auto path = run / "manifest.yaml";
  if (!std::filesystem::exists(path))
    throw FileError::whole(run.string(), "not a simulator recording (no manifest.yaml; see `wiln sim drive`)");
  YAML::Node m;
  try {
    m = YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    throw FileError::whole(path.string(), e.what());
  }
  RunManifest r;
  try {
    if (m["format"].as<std::string>() != "wiln-sim-run" || m["version"].as<int>() != 1)
      throw FileError::whole(path.string(), "not a wiln-sim-run version 1 manifest");
    r.world_seed = m["world"]["seed"].as<std::uint64_t>();
    r.world_hash = m["world"]["hash"].as<std::string>();
    r.world_days_after = m["world"]["days_after"].as<double>();
    for (const auto& kv : m["run"]) r.run[kv.first.as<std::string>()] = kv.second.as<std::string>();
    r.base_lidar = parse_xyz_rpy(m["frames"]["lidar_extrinsic"].as<std::string>());
    r.base_imu = parse_xyz_rpy(m["frames"]["imu_extrinsic"].as<std::string>());
    r.track_width = m["files"]["wheels"]["track_width"].as<double>();
    r.sweeps = m["files"]["sweeps"]["count"].as<std::int64_t>();
    r.sweeps_written_every = m["files"]["sweeps"]["written_every"].as<int>();
    r.sweeps_written = m["files"]["sweeps"]["written"].as<bool>();
  } catch (const YAML::Exception& e) {
    throw FileError::whole(path.string(), std::string("missing or malformed key: ") + e.what());
  }
  if (!(r.track_width > 0)) throw FileError::whole(path.string(), "files.wheels.track_width must be positive");
  return r;
}

std::vector<SweepEntry> read_sweep_index(const std::filesystem::path& p) {
  std::ifstream in(p);
  if (!in) throw FileError::whole(p.string(), "cannot open");
  std::vector<SweepEntry> out;
  std::string line;
  std::uint64_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (n == 1 || line.empty()) continue;
    std::vector<std::string> cells;
    std::istringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    if (cells.size() != 4) throw FileError::at_line(p.string(), n, "expected 4 columns (index,stamp,file,points)");
    SweepEntry e;
    try {
      std::size_t used = 0;
      e.index = std::stoll(cells[0], &used);
      if (used != cells[0].size()) throw std::invalid_argument(cells[0]);
      e.stamp = std::stod(cells[1], &used);
      if (used != cells[1].size() || !std::isfinite(e.stamp)) throw std::invalid_argument(cells[1]);
    } catch (const std::exception&) {
      throw FileError::at_line(p.string(), n, "not a number in '" + line + "'");
    }
    e.file = cells[2];
    if (!out.empty() && !(e.stamp > out.back().stamp))
      throw FileError::at_line(p.string(), n, "sweep stamps must increase");
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace wiln::sim

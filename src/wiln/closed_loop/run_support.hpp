#pragma once
// What the simulator's closed loop and the replays of recordings share: one sweep's row of the run series,
// the run folder, and the ground-truth conventions of closed_loop.hpp. Internal to closed_loop.
#include <chrono>
#include <filesystem>
#include <string>

#include "wiln/analysis/run_series.hpp"
#include "wiln/closed_loop/closed_loop.hpp"
#include "wiln/core/reference_path.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/teach_repeat/session.hpp"

namespace wiln::closed_loop::detail {

inline double pose_distance(const Isometry3& a, const Isometry3& b) {
  return (a.translation() - b.translation()).norm();
}

// The per-sweep CSV row of a processed sweep (localization, ICP, costs); the caller adds the errors it knows.
analysis::SweepRecord sweep_row(const teach_repeat::SweepRecord& rec, double t, double distance);

// Summary, wall time, and (when `out` is set) the run folder: sweeps.csv and summary.json.
RunOutcome finish_run(const analysis::RunSeries& series, const std::filesystem::path& out, const std::string& map,
                      std::chrono::steady_clock::time_point wall0);

}  // namespace wiln::closed_loop::detail

#include "wiln/closed_loop/run_support.hpp"

#include <cmath>

#include <Eigen/Geometry>

namespace wiln::closed_loop::detail {

analysis::SweepRecord sweep_row(const teach_repeat::SweepRecord& rec, double t, double distance) {
  analysis::SweepRecord row;
  row.t = t;
  row.distance = distance;
  row.accepted = rec.localization.accepted ? 1 : 0;
  if (rec.localization.icp.iterations > 0) {
    row.icp_iterations = rec.localization.icp.iterations;
    row.icp_residual = rec.localization.icp.residual;
    row.icp_overlap = rec.localization.icp.overlap;
  }
  row.processing_ms = rec.processing_ms;
  row.map_update_ms = rec.map_update_ms;
  row.local_map_points = static_cast<double>(rec.local_map_points);
  return row;
}

RunOutcome finish_run(const analysis::RunSeries& series, const std::filesystem::path& out, const std::string& map,
                      std::chrono::steady_clock::time_point wall0) {
  RunOutcome outcome;
  outcome.summary = series.summary();
  outcome.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  outcome.map_name = map;
  outcome.folder = out;
  if (!out.empty()) {
    std::filesystem::create_directories(out);
    analysis::write_series_csv(out / "sweeps.csv", series);
    analysis::write_summary_json(out / "summary.json", outcome.summary);
  }
  outcome.series = series;
  return outcome;
}

}  // namespace wiln::closed_loop::detail

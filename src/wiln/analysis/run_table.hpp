#pragma once
// The report's Table 2 (overview of the runs), with the path-following columns of §5.4: one row per run,
// printed as an aligned text table (terminal) or as Markdown (docs), with a Total row as the report has.
#include <cstdint>
#include <string>
#include <vector>

#include "wiln/analysis/run_series.hpp"

namespace wiln::analysis {

struct TableRow {
  std::string run_id, path, condition;
  double duration_s = 0;
  double distance_km = 0;
  std::int64_t sweeps = 0;                 // #𝒫, scans of the run
  int interventions = 0;
  double cross_track_median_m = kUnknown;  // NaN → "–"
  double cross_track_max_m = kUnknown;
  double processing_ms_median = kUnknown;
};

TableRow table_row(const RunSummary& s);

// Columns: ID, Path, Condition, Duration (hh:mm), Distance (km), #P, Interventions, CT median (m), CT max (m),
// Processing median (ms). The Total row sums duration, distance, sweeps and interventions ("–" elsewhere: a
// median of medians is not the median of the runs).
std::string format_table_text(const std::vector<TableRow>& rows, bool total = true);
std::string format_table_markdown(const std::vector<TableRow>& rows, bool total = true);

// "hh:mm" of a duration in seconds (rounded to the minute).
std::string hh_mm(double seconds);

}  // namespace wiln::analysis

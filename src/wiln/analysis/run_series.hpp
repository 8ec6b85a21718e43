#pragma once
// One repeat run as the report evaluates it (§5.1–5.4, Table 2, Fig. 11): a record per lidar sweep (distance
// travelled, cross-track and heading error of the path follower, localization error against ground truth, ICP
// diagnostics, processing time), the interventions, and a summary with the report's statistics. Unknown values
// are NaN (no ground truth, sweep not registered) and are left out of the statistics.
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace wiln::analysis {

inline constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();

struct SweepRecord {
  double t = 0;                            // s
  double distance = 0;                     // m travelled since the run start (non-decreasing)
  double cross_track = kUnknown;           // m (report §5.1)
  double heading_error = kUnknown;         // rad, θ_e of the controller
  double localization_error = kUnknown;    // m, |estimated − true| position
  int icp_iterations = -1;                 // −1 unknown
  double icp_residual = kUnknown;          // mean point-to-plane residual, m
  double icp_overlap = kUnknown;           // scan overlap (§5.3): share of reading points within 0.5 m of the map
  double processing_ms = kUnknown;         // wall time of the sweep's processing
  // Closed-loop runs in the simulator also know:
  double cross_track_true = kUnknown;      // m, the true pose against the taught true path (what hits trees)
  int accepted = -1;                       // 1 localization accepted, 0 rejected, −1 unknown
  double map_update_ms = kUnknown;         // teach: insertion + normals + dynamic filter (teach_repeat::SweepRecord's:
                                           // with the background update, one that completed during this sweep)
  double local_map_points = kUnknown;      // points in RAM (the voxel manager's local map)
};

struct Intervention {
  std::string cause;        // "localization_failure", "battery", "collision", …
  double distance_m = 0;    // where along the run
  bool is_localization_failure() const;  // cause mentions "locali" (drawn as red crosses in Fig. 11)
};

struct RunSummary {
  std::string run_id, path, condition;
  double duration_s = 0, distance_m = 0;
  std::int64_t sweeps = 0;
  bool completed = false;
  std::vector<Intervention> interventions;
  // Every stop of a repeat for a localization failure (§3.4), including those it recovered from by itself
  // (localized again within the recover window); the ones that needed the operator are interventions too.
  std::vector<Intervention> localization_stops;
  int collisions = 0;
  double cross_track_median_m = kUnknown, cross_track_max_m = kUnknown;
  double cross_track_true_median_m = kUnknown, cross_track_true_max_m = kUnknown;
  std::int64_t rejected_sweeps = 0;  // localization not accepted
  double heading_error_median_rad = kUnknown;  // of |θ_e|
  double localization_error_median_m = kUnknown, localization_error_p95_m = kUnknown,
         localization_error_max_m = kUnknown;
  double processing_ms_median = kUnknown, processing_ms_p99 = kUnknown;
  // Planar distance from the robot to the path's last pose where the repeat stopped at the goal: ≤ τ_g when
  // reached, more when it passed the end laterally (completed all the same: no operator was needed).
  double goal_distance_m = kUnknown;
};

struct RunSeries {
  std::string run_id, path, condition;  // e.g. "R9", "B'", "snowstorm"
  std::vector<SweepRecord> records;
  std::vector<Intervention> interventions;
  std::vector<Intervention> localization_stops;  // RunSummary::localization_stops
  int collisions = 0;
  bool completed = false;
  double goal_distance_m = kUnknown;  // RunSummary::goal_distance_m

  // Appends a record. Throws wiln::Error for a non-finite time or distance, a time not after the previous one,
  // a distance that decreases, or a negative cross-track / localization error / processing time.
  void add(const SweepRecord& r);
  // Throws wiln::Error for an empty cause or a non-finite distance.
  void add_intervention(std::string cause, double distance_m);
  void add_localization_stop(std::string cause, double distance_m);  // the same checks
  RunSummary summary() const;
};

// summary.json: an object with the keys distance_m, completed, interventions ([{cause, distance_m}]),
// localization_stops (the same form), collisions, cross_track_median_m, cross_track_max_m, localization_error_median_m, localization_error_p95_m,
// localization_error_max_m, processing_ms_median, processing_ms_p99, and run_id, path, condition, duration_s,
// sweeps, heading_error_median_rad, goal_distance_m. Unknown statistics are null.
std::string summary_json(const RunSummary& s);
void write_summary_json(const std::filesystem::path& file, const RunSummary& s);  // atomic
// JSON string literal of `text` (quotes included; ", \ and control characters escaped).
std::string json_string(const std::string& text);

// CSV of the records: a header line then one line per sweep; unknown values as "nan". Written atomically.
void write_series_csv(const std::filesystem::path& file, const RunSeries& series);
// Reads that CSV back into `series.records` (metadata is not in the CSV). Throws wiln::FileError naming the
// line for a wrong header, a wrong field count, a value that is not a number, or a record add() rejects.
RunSeries read_series_csv(const std::filesystem::path& file);

}  // namespace wiln::analysis

#pragma once
// The report's Fig. 11 as SVG: cross-track error (m) against distance travelled (m), one polyline per run,
// coloured by path (A orange, B green, C pink as in the report), localization-failure interventions as red
// crosses and other interventions (R7's battery) as blue crosses, axes with ticks and labels, a legend, and
// optionally the trail half-width (2.25 m, §4.3) as a dashed line.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "wiln/analysis/run_series.hpp"

namespace wiln::analysis {

struct PlotMarker {
  double distance = 0, cross_track = 0;
  bool localization_failure = true;  // red cross; otherwise blue
};

struct PlotRun {
  std::string label;  // run id
  std::string path;   // colour key
  std::vector<double> distance, cross_track;  // same size; NaN cross-track samples are skipped
  std::vector<PlotMarker> markers;
};

// From a series: its records, and a marker per intervention at the cross-track error where it happened.
PlotRun plot_run(const RunSeries& series);

struct CrossTrackPlotOptions {
  double width = 960, height = 480;     // px
  double trail_half_width = 2.25;       // m; ≤ 0: no line
  std::size_t max_points_per_run = 2000;  // longer series are decimated (decimate_keep_extrema)
  std::string title = "Cross-track error with respect to distance travelled";
};

// Indices to draw for a long series: the first and last, then per bucket of consecutive samples its minimum
// and maximum in order (one index when they coincide), so every peak survives. At most max(max_points, 4)
// indices; all of them when n ≤ max_points. NaN samples are never chosen.
std::vector<std::size_t> decimate_keep_extrema(const std::vector<double>& y, std::size_t max_points);

// Colour of a path: A, B, C as the report (a trailing ' — a run started at the other end — is ignored),
// others from a fixed palette in order of appearance.
std::string path_colour(const std::string& path, std::size_t other_index);

// Throws wiln::Error when a run's distance and cross_track sizes differ or a distance is not finite.
std::string cross_track_svg(const std::vector<PlotRun>& runs, const CrossTrackPlotOptions& options = {});
void write_cross_track_svg(const std::filesystem::path& file, const std::vector<PlotRun>& runs,
                           const CrossTrackPlotOptions& options = {});  // atomic

}  // namespace wiln::analysis

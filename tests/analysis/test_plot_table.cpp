// The Fig. 11 SVG plot and the Table 2 formatter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "mini_parsers.hpp"
#include "test_support.hpp"
#include "wiln/analysis/cross_track_plot.hpp"
#include "wiln/analysis/run_table.hpp"
#include "wiln/core/error.hpp"

using namespace wiln;
using namespace wiln::analysis;
using namespace wiln::analysis::test;

namespace {
// A run of n sweeps over `length` metres: a smooth error with a peak at 60 % of the run.
RunSeries synthetic(const std::string& id, const std::string& path, int n, double length, double peak) {
  RunSeries s;
  s.run_id = id;
  s.path = path;
  for (int i = 0; i < n; ++i) {
    SweepRecord r;
    r.t = 0.1 * i;
    r.distance = length * i / (n - 1);
    const double u = static_cast<double>(i) / (n - 1);
    r.cross_track = 0.08 + 0.05 * std::sin(40 * u) * std::sin(40 * u) + peak * std::exp(-std::pow((u - 0.6) / 0.002, 2));
    r.processing_ms = 30;
    s.add(r);
  }
  return s;
}

std::vector<std::string> polylines(const std::string& svg) {
  std::vector<std::string> out;
  for (std::size_t i = svg.find("<polyline"); i != std::string::npos; i = svg.find("<polyline", i + 1))
    out.push_back(svg.substr(i, svg.find("/>", i) - i));
  return out;
}

std::vector<std::pair<double, double>> points_of(const std::string& polyline) {
  const std::size_t a = polyline.find("points=\"") + 8;
  std::istringstream in(polyline.substr(a, polyline.find('"', a) - a));
  std::vector<std::pair<double, double>> p;
  std::string tok;
  while (in >> tok) {
    const auto c = tok.find(',');
    p.emplace_back(std::stod(tok.substr(0, c)), std::stod(tok.substr(c + 1)));
  }
  return p;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t i = s.find(what); i != std::string::npos; i = s.find(what, i + 1)) ++n;
  return n;
}
}  // namespace

TEST(Decimation, KeepsEveryPeakAndRespectsTheBudget) {
  WILN_SEEDED_RNG();
  std::uniform_int_distribution<int> size(1, 20000);
  std::uniform_int_distribution<int> budget(4, 3000);
  std::exponential_distribution<double> err(10.0);
  for (int trial = 0; trial < 100; ++trial) {
    std::vector<double> y(static_cast<std::size_t>(size(rng)));
    for (double& v : y) v = err(rng);
    if (y.size() > 3) y[y.size() / 3] = std::nan("");
    const std::size_t max_points = static_cast<std::size_t>(budget(rng));
    const auto idx = decimate_keep_extrema(y, max_points);
    std::size_t valid = 0;
    for (double v : y) valid += !std::isnan(v);
    if (valid <= max_points) {
      EXPECT_EQ(idx.size(), valid);
    } else {
      EXPECT_LE(idx.size(), max_points);
      EXPECT_GE(idx.size(), max_points / 2);
    }
    EXPECT_TRUE(std::is_sorted(idx.begin(), idx.end()));
    EXPECT_TRUE(std::adjacent_find(idx.begin(), idx.end()) == idx.end());
    double kept_max = 0, true_max = 0;
    for (double v : y)
      if (!std::isnan(v)) true_max = std::max(true_max, v);
    for (auto i : idx) {
      ASSERT_FALSE(std::isnan(y[i]));
      kept_max = std::max(kept_max, y[i]);
    }
    EXPECT_EQ(kept_max, true_max);
  }
}

TEST(CrossTrackPlot, WellFormedSvgWithOnePolylinePerRun) {
  std::vector<PlotRun> runs;
  std::vector<RunSeries> series{synthetic("R2", "B", 16183, 1500, 0.6), synthetic("R5", "B'", 300, 1500, 0.2),
                                synthetic("R1", "C", 13758, 1000, 0.4), synthetic("R7", "A'", 8862, 800, 0.0),
                                synthetic("X1", "D", 50, 300, 0.0)};
  series[0].add_intervention("localization_failure", 900.0);
  series[0].add_intervention("localization failure (snow accumulation)", 1200.0);
  series[3].add_intervention("battery", 800.0);
  for (const auto& s : series) runs.push_back(plot_run(s));
  CrossTrackPlotOptions o;
  o.max_points_per_run = 1500;
  const std::string svg = cross_track_svg(runs, o);
  std::vector<std::string> names;
  ASSERT_NO_THROW(names = check_xml(svg));
  EXPECT_EQ(names.front(), "svg");

  const auto lines = polylines(svg);
  ASSERT_EQ(lines.size(), runs.size());
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const auto pts = points_of(lines[k]);
    EXPECT_EQ(pts.size(), decimate_keep_extrema(runs[k].cross_track, o.max_points_per_run).size()) << k;
    EXPECT_LE(pts.size(), o.max_points_per_run);
    if (runs[k].cross_track.size() <= o.max_points_per_run) {
      EXPECT_EQ(pts.size(), runs[k].cross_track.size());
    }
    EXPECT_NE(lines[k].find("data-run=\"" + runs[k].label + "\""), std::string::npos);
  }
  // The peak of R2 (0.68 m) is drawn: the highest point of its polyline (smallest SVG y) matches the
  // highest point of the undecimated series mapped the same way, i.e. the polyline's minimum y is the same
  // whether or not it was decimated.
  CrossTrackPlotOptions all = o;
  all.max_points_per_run = 100000;
  const auto full = points_of(polylines(cross_track_svg(runs, all))[0]);
  const auto dec = points_of(lines[0]);
  auto min_y = [](const auto& p) {
    return std::min_element(p.begin(), p.end(), [](auto& a, auto& b) { return a.second < b.second; })->second;
  };
  EXPECT_EQ(min_y(full), min_y(dec));
  // Colours per path as the report: B (and B') green, C pink, A orange; D from the palette.
  EXPECT_NE(lines[0].find("#2ca02c"), std::string::npos);
  EXPECT_NE(lines[1].find("#2ca02c"), std::string::npos);
  EXPECT_NE(lines[2].find("#e377c2"), std::string::npos);
  EXPECT_NE(lines[3].find("#ff7f0e"), std::string::npos);
  // Two red crosses (localization failures), one blue (battery), plus one of each in the legend.
  EXPECT_EQ(count(svg, "class=\"marker localization-failure\""), 2u);
  EXPECT_EQ(count(svg, "class=\"marker intervention\""), 1u);
  EXPECT_EQ(count(svg, "class=\"legend-marker\""), 2u);
  EXPECT_NE(svg.find("Localization failure"), std::string::npos);
  // One legend entry per path (B and B' are both path B), names escaped.
  EXPECT_EQ(count(svg, ">Path B</text>"), 1u);
  EXPECT_EQ(count(svg, ">Path B&apos;</text>"), 0u);
  EXPECT_EQ(count(svg, ">Path D</text>"), 1u);
  // Axis labels, ticks and the trail half-width line.
  EXPECT_NE(svg.find("Distance travelled (m)"), std::string::npos);
  EXPECT_NE(svg.find("Cross-track error (m)"), std::string::npos);
  EXPECT_NE(svg.find(">1000</text>"), std::string::npos);
  EXPECT_EQ(count(svg, "class=\"trail\""), 1u);
  CrossTrackPlotOptions no_trail;
  no_trail.trail_half_width = 0;
  EXPECT_EQ(count(cross_track_svg(runs, no_trail), "class=\"trail\""), 0u);
  // Every plotted point lies inside the plot frame.
  for (const auto& l : lines)
    for (const auto& [x, y] : points_of(l)) {
      EXPECT_GE(x, 70 - 1e-9);
      EXPECT_LE(x, o.width - 200 + 1e-9);
      EXPECT_GE(y, 40 - 1e-9);
      EXPECT_LE(y, o.height - 55 + 1e-9);
    }
}

TEST(CrossTrackPlot, WritesAtomicallyAndRejectsBadRuns) {
  const auto dir = std::filesystem::temp_directory_path() / ("wiln_plot_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::vector<PlotRun> runs{plot_run(synthetic("R1", "A", 100, 50, 0.1))};
  write_cross_track_svg(dir / "fig11.svg", runs);
  std::ifstream in(dir / "fig11.svg");
  const std::string text{std::istreambuf_iterator<char>(in), {}};
  EXPECT_NO_THROW(check_xml(text));
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(dir);
  PlotRun bad;
  bad.label = "R<1>";
  bad.distance = {0, 1};
  bad.cross_track = {0.1};
  EXPECT_THROW(cross_track_svg({bad}), Error);
  bad.cross_track = {0.1, 0.2};
  bad.distance[1] = std::nan("");
  EXPECT_THROW(cross_track_svg({bad}), Error);
  // Labels and path names are escaped.
  PlotRun odd = plot_run(synthetic("a<b&c", "P&Q\"", 20, 10, 0.0));
  const std::string svg = cross_track_svg({odd});
  EXPECT_NO_THROW(check_xml(svg));
  EXPECT_NE(svg.find("data-run=\"a&lt;b&amp;c\""), std::string::npos);
  EXPECT_NE(svg.find("Path P&amp;Q&quot;"), std::string::npos);
  // No runs at all still gives a valid (empty) figure.
  EXPECT_NO_THROW(check_xml(cross_track_svg({})));
}

TEST(RunTable, AlignedTextAndMarkdown) {
  RunSeries a = synthetic("R2", "B", 16183, 1500, 0.6);
  a.condition = "sunny";
  RunSeries b = synthetic("R11", "B", 19443, 1500, 1.1);
  b.condition = "night | −10 °C";
  b.add_intervention("localization_failure", 700);
  RunSeries c = synthetic("R1", "C", 13758, 1000, 0.3);
  std::vector<TableRow> rows{table_row(a.summary()), table_row(b.summary()), table_row(c.summary())};
  rows[2].processing_ms_median = kUnknown;  // a run without timing

  const std::string text = format_table_text(rows);
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 1 + 1 + 3 + 1 + 1u);  // header, rule, rows, rule, total
  EXPECT_EQ(lines[0].rfind("ID", 0), 0u);
  // Right-aligned numeric columns: the distance values end where their header ends.
  const std::size_t dist_end = lines[0].find("Distance (km)") + std::string("Distance (km)").size();
  for (int i : {2, 3, 4, 6}) {
    const std::size_t p = lines[i].find(i == 6 ? "4.00" : i == 4 ? "1.00" : "1.50");
    ASSERT_NE(p, std::string::npos) << lines[i];
    auto width_before = [](const std::string& s, std::size_t bytes) {
      std::size_t n = 0;
      for (std::size_t k = 0; k < bytes; ++k) n += (static_cast<unsigned char>(s[k]) & 0xC0) != 0x80;
      return n;
    };
    EXPECT_EQ(width_before(lines[i], p) + 4, dist_end) << lines[i];
  }
  EXPECT_NE(lines[6].find("Total"), std::string::npos);
  EXPECT_NE(lines[6].find("3 runs"), std::string::npos);
  EXPECT_NE(lines[6].find(std::to_string(16183 + 19443 + 13758)), std::string::npos);
  EXPECT_NE(lines[4].find("–"), std::string::npos);  // unknown processing time
  EXPECT_NE(lines[2].find("00:27"), std::string::npos);  // 16183 sweeps at 10 Hz = 26.97 min

  const std::string md = format_table_markdown(rows);
  std::vector<std::string> mlines;
  std::istringstream min(md);
  for (std::string l; std::getline(min, l);) mlines.push_back(l);
  ASSERT_EQ(mlines.size(), 2 + 3 + 1u);
  const std::size_t columns = 10;
  for (const auto& l : mlines) {
    std::size_t pipes = 0;
    for (std::size_t k = 0; k < l.size(); ++k) pipes += l[k] == '|' && (k == 0 || l[k - 1] != '\\');
    EXPECT_EQ(pipes, columns + 1) << l;
  }
  EXPECT_NE(md.find("night \\| −10 °C"), std::string::npos);
  EXPECT_NE(mlines[1].find("---:"), std::string::npos);
  EXPECT_NE(mlines.back().find("**Total**"), std::string::npos);
  EXPECT_NE(mlines.back().find("**4.00**"), std::string::npos);
  EXPECT_EQ(hh_mm(7 * 3600 + 13 * 60 + 20), "07:13");
  EXPECT_EQ(hh_mm(-1), "–");
}

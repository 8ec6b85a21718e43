#include "wiln/analysis/cross_track_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"

namespace wiln::analysis {

namespace {
std::string xml_escape(const std::string& s) {
  std::string o;
  for (const char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&apos;"; break;
      default:
        // Control characters are not allowed in XML 1.0 text.
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\t' || c == '\n') o += c;
    }
  }
  return o;
}

std::string fmt(double v, int decimals = 2) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// Tick step of 1, 2 or 5 × 10^k giving about `target` intervals over `range`.
double nice_step(double range, int target) {
  const double raw = range / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double n = raw / mag;
  return (n < 1.5 ? 1 : n < 3 ? 2 : n < 7 ? 5 : 10) * mag;
}

int decimals_for(double step) { return step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9)); }

const char* const kRed = "#d62728";
const char* const kBlue = "#1f77b4";
}  // namespace

PlotRun plot_run(const RunSeries& series) {
  PlotRun r;
  r.label = series.run_id;
  r.path = series.path;
  for (const SweepRecord& s : series.records) {
    r.distance.push_back(s.distance);
    r.cross_track.push_back(s.cross_track);
  }
  for (const Intervention& iv : series.interventions) {
    // The cross-track error at the intervention: of the last sweep at or before it with a known value.
    double ct = 0;
    for (const SweepRecord& s : series.records) {
      if (s.distance > iv.distance_m) break;
      if (!std::isnan(s.cross_track)) ct = s.cross_track;
    }
    r.markers.push_back({iv.distance_m, ct, iv.is_localization_failure()});
  }
  return r;
}

std::vector<std::size_t> decimate_keep_extrema(const std::vector<double>& y, std::size_t max_points) {
  std::vector<std::size_t> valid;
  for (std::size_t i = 0; i < y.size(); ++i)
    if (!std::isnan(y[i])) valid.push_back(i);
  max_points = std::max<std::size_t>(max_points, 4);
  if (valid.size() <= max_points) return valid;
  std::vector<std::size_t> out{valid.front()};
  const std::size_t inner = valid.size() - 2, buckets = (max_points - 2) / 2;
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t lo = 1 + b * inner / buckets, hi = 1 + (b + 1) * inner / buckets;  // [lo, hi) in `valid`
    std::size_t mn = lo, mx = lo;
    for (std::size_t k = lo; k < hi; ++k) {
      if (y[valid[k]] < y[valid[mn]]) mn = k;
      if (y[valid[k]] > y[valid[mx]]) mx = k;
    }
    out.push_back(valid[std::min(mn, mx)]);
    if (mn != mx) out.push_back(valid[std::max(mn, mx)]);
  }
  out.push_back(valid.back());
  return out;
}

std::string path_colour(const std::string& path, std::size_t other_index) {
  std::string p = path;
  while (!p.empty() && (p.back() == '\'' || p.back() == ' ')) p.pop_back();  // B' is path B from its end
  if (p == "A") return "#ff7f0e";  // orange
  if (p == "B") return "#2ca02c";  // green
  if (p == "C") return "#e377c2";  // pink
  static const char* const palette[] = {"#9467bd", "#8c564b", "#7f7f7f", "#bcbd22", "#17becf", "#393b79"};
  return palette[other_index % (sizeof palette / sizeof *palette)];
}

std::string cross_track_svg(const std::vector<PlotRun>& runs, const CrossTrackPlotOptions& o) {
  double x_max = 0, y_max = 0, y_min = 0;
  for (const PlotRun& r : runs) {
    if (r.distance.size() != r.cross_track.size())
      throw Error("cross-track plot: run '" + r.label + "' has " + std::to_string(r.distance.size()) +
                  " distances but " + std::to_string(r.cross_track.size()) + " cross-track values");
    for (std::size_t i = 0; i < r.distance.size(); ++i) {
      if (!std::isfinite(r.distance[i])) throw Error("cross-track plot: run '" + r.label + "': non-finite distance");
      x_max = std::max(x_max, r.distance[i]);
      if (std::isfinite(r.cross_track[i])) {
        y_max = std::max(y_max, r.cross_track[i]);
        y_min = std::min(y_min, r.cross_track[i]);
      }
    }
    for (const PlotMarker& m : r.markers) {
      x_max = std::max(x_max, m.distance);
      y_max = std::max(y_max, m.cross_track);
    }
  }
  if (o.trail_half_width > 0) y_max = std::max(y_max, o.trail_half_width * 1.1);
  if (x_max <= 0) x_max = 1;
  if (y_max <= y_min) y_max = y_min + 1;
  const double xs = nice_step(x_max, 8), ys = nice_step(y_max - y_min, 6);
  x_max = std::ceil(x_max / xs - 1e-9) * xs;
  y_max = std::ceil(y_max / ys - 1e-9) * ys;
  y_min = std::floor(y_min / ys + 1e-9) * ys;

  const double left = 70, right = 200, top = 40, bottom = 55;
  const double pw = o.width - left - right, ph = o.height - top - bottom;
  auto X = [&](double v) { return left + v / x_max * pw; };
  auto Y = [&](double v) { return top + (y_max - v) / (y_max - y_min) * ph; };

  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fmt(o.width, 0) + "\" height=\"" + fmt(o.height, 0) +
       "\" viewBox=\"0 0 " + fmt(o.width, 0) + " " + fmt(o.height, 0) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect x=\"0\" y=\"0\" width=\"" + fmt(o.width, 0) + "\" height=\"" + fmt(o.height, 0) + "\" fill=\"white\"/>\n";
  s += "<text x=\"" + fmt(left + pw / 2) + "\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">" + xml_escape(o.title) +
       "</text>\n";

  // Grid, ticks and labels.
  s += "<g class=\"axes\" stroke=\"#000\" stroke-width=\"1\">\n";
  for (double v = 0; v <= x_max + xs * 1e-6; v += xs) {
    s += "<line x1=\"" + fmt(X(v)) + "\" y1=\"" + fmt(top) + "\" x2=\"" + fmt(X(v)) + "\" y2=\"" + fmt(top + ph) +
         "\" stroke=\"#e0e0e0\"/>\n";
    s += "<line x1=\"" + fmt(X(v)) + "\" y1=\"" + fmt(top + ph) + "\" x2=\"" + fmt(X(v)) + "\" y2=\"" + fmt(top + ph + 5) +
         "\"/>\n";
    s += "<text x=\"" + fmt(X(v)) + "\" y=\"" + fmt(top + ph + 18) + "\" text-anchor=\"middle\" stroke=\"none\">" +
         fmt(v, decimals_for(xs)) + "</text>\n";
  }
  for (double v = y_min; v <= y_max + ys * 1e-6; v += ys) {
    s += "<line x1=\"" + fmt(left) + "\" y1=\"" + fmt(Y(v)) + "\" x2=\"" + fmt(left + pw) + "\" y2=\"" + fmt(Y(v)) +
         "\" stroke=\"#e0e0e0\"/>\n";
    s += "<line x1=\"" + fmt(left - 5) + "\" y1=\"" + fmt(Y(v)) + "\" x2=\"" + fmt(left) + "\" y2=\"" + fmt(Y(v)) + "\"/>\n";
    s += "<text x=\"" + fmt(left - 8) + "\" y=\"" + fmt(Y(v) + 4) + "\" text-anchor=\"end\" stroke=\"none\">" +
         fmt(v, decimals_for(ys)) + "</text>\n";
  }
  s += "<rect x=\"" + fmt(left) + "\" y=\"" + fmt(top) + "\" width=\"" + fmt(pw) + "\" height=\"" + fmt(ph) +
       "\" fill=\"none\"/>\n";
  s += "</g>\n";
  s += "<text x=\"" + fmt(left + pw / 2) + "\" y=\"" + fmt(o.height - 12) +
       "\" text-anchor=\"middle\">Distance travelled (m)</text>\n";
  s += "<text x=\"18\" y=\"" + fmt(top + ph / 2) + "\" text-anchor=\"middle\" transform=\"rotate(-90 18 " +
       fmt(top + ph / 2) + ")\">Cross-track error (m)</text>\n";

  if (o.trail_half_width > 0)
    s += "<line class=\"trail\" x1=\"" + fmt(left) + "\" y1=\"" + fmt(Y(o.trail_half_width)) + "\" x2=\"" +
         fmt(left + pw) + "\" y2=\"" + fmt(Y(o.trail_half_width)) +
         "\" stroke=\"#555\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/>\n";

  // Runs, then markers on top. Colour and legend entry per path; a run from the other end (B') is its path.
  auto base_path = [](std::string p) {
    while (!p.empty() && (p.back() == '\'' || p.back() == ' ')) p.pop_back();
    return p;
  };
  std::vector<std::string> legend_paths;
  std::map<std::string, std::string> colours;
  std::size_t others = 0;
  for (const PlotRun& r : runs)
    if (const std::string b = base_path(r.path); !colours.count(b)) {
      const bool known = b == "A" || b == "B" || b == "C";
      colours[b] = path_colour(b, known ? 0 : others++);
      legend_paths.push_back(b);
    }
  for (const PlotRun& r : runs) {
    s += "<polyline class=\"run\" data-run=\"" + xml_escape(r.label) + "\" fill=\"none\" stroke=\"" + colours[base_path(r.path)] +
         "\" stroke-width=\"1.2\" points=\"";
    bool first = true;
    for (const std::size_t i : decimate_keep_extrema(r.cross_track, o.max_points_per_run)) {
      // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string&&.
      if (!first) s += ' ';
      s.append(fmt(X(r.distance[i]))).append(",").append(fmt(Y(r.cross_track[i])));
      first = false;
    }
    s += "\"/>\n";
  }
  bool any_loc = false, any_other = false;
  auto cross = [&](double cx, double cy, const char* colour, const std::string& cls) {
    const double h = 5;
    return "<g class=\"" + cls + "\" stroke=\"" + colour + "\" stroke-width=\"2\"><line x1=\"" + fmt(cx - h) + "\" y1=\"" +
           fmt(cy - h) + "\" x2=\"" + fmt(cx + h) + "\" y2=\"" + fmt(cy + h) + "\"/><line x1=\"" + fmt(cx - h) +
           "\" y1=\"" + fmt(cy + h) + "\" x2=\"" + fmt(cx + h) + "\" y2=\"" + fmt(cy - h) + "\"/></g>\n";
  };
  for (const PlotRun& r : runs)
    for (const PlotMarker& m : r.markers) {
      (m.localization_failure ? any_loc : any_other) = true;
      s += cross(X(m.distance), Y(m.cross_track), m.localization_failure ? kRed : kBlue,
                 m.localization_failure ? "marker localization-failure" : "marker intervention");
    }

  // Legend, right of the plot.
  double ly = top + 10;
  const double lx = left + pw + 20;
  s += "<g class=\"legend\">\n";
  for (const std::string& p : legend_paths) {
    s += "<line x1=\"" + fmt(lx) + "\" y1=\"" + fmt(ly) + "\" x2=\"" + fmt(lx + 24) + "\" y2=\"" + fmt(ly) +
         "\" stroke=\"" + colours[p] + "\" stroke-width=\"2\"/>\n";
    s += "<text x=\"" + fmt(lx + 32) + "\" y=\"" + fmt(ly + 4) + "\">Path " + xml_escape(p) + "</text>\n";
    ly += 20;
  }
  if (any_loc) {
    s += cross(lx + 12, ly, kRed, "legend-marker");
    s += "<text x=\"" + fmt(lx + 32) + "\" y=\"" + fmt(ly + 4) + "\">Localization failure</text>\n";
    ly += 20;
  }
  if (any_other) {
    s += cross(lx + 12, ly, kBlue, "legend-marker");
    s += "<text x=\"" + fmt(lx + 32) + "\" y=\"" + fmt(ly + 4) + "\">Other intervention</text>\n";
    ly += 20;
  }
  if (o.trail_half_width > 0) {
    s += "<line x1=\"" + fmt(lx) + "\" y1=\"" + fmt(ly) + "\" x2=\"" + fmt(lx + 24) + "\" y2=\"" + fmt(ly) +
         "\" stroke=\"#555\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/>\n";
    s += "<text x=\"" + fmt(lx + 32) + "\" y=\"" + fmt(ly + 4) + "\">Trail half-width (" + fmt(o.trail_half_width) +
         " m)</text>\n";
  }
  s += "</g>\n</svg>\n";
  return s;
}

void write_cross_track_svg(const std::filesystem::path& file, const std::vector<PlotRun>& runs,
                           const CrossTrackPlotOptions& options) {
  io::write_text_atomic(file, cross_track_svg(runs, options));
}

}  // namespace wiln::analysis

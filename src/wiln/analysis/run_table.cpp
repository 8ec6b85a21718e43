#include "wiln/analysis/run_table.hpp"

#include <cmath>
#include <cstdio>

namespace wiln::analysis {

namespace {
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "–";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

const std::vector<std::string>& headers() {
  static const std::vector<std::string> h{"ID",          "Path",          "Condition",          "Duration (hh:mm)",
                                          "Distance (km)", "#P",          "Interventions",      "CT median (m)",
                                          "CT max (m)",  "Proc. median (ms)"};
  return h;
}
// Numeric columns are right-aligned.
bool numeric(std::size_t col) { return col >= 3; }

std::vector<std::vector<std::string>> cells(const std::vector<TableRow>& rows, bool total) {
  std::vector<std::vector<std::string>> out;
  double dur = 0, dist = 0;
  std::int64_t sweeps = 0;
  int iv = 0;
  for (const TableRow& r : rows) {
    out.push_back({r.run_id, r.path, r.condition.empty() ? "–" : r.condition, hh_mm(r.duration_s),
                   fixed(r.distance_km, 2), std::to_string(r.sweeps), std::to_string(r.interventions),
                   fixed(r.cross_track_median_m, 3), fixed(r.cross_track_max_m, 2), fixed(r.processing_ms_median, 1)});
    dur += r.duration_s;
    dist += r.distance_km;
    sweeps += r.sweeps;
    iv += r.interventions;
  }
  if (total)
    out.push_back({"Total", std::to_string(rows.size()) + (rows.size() == 1 ? " run" : " runs"), "–", hh_mm(dur),
                   fixed(dist, 2), std::to_string(sweeps), std::to_string(iv), "–", "–", "–"});
  return out;
}

// Display width in characters (UTF-8: count the bytes that start a code point).
std::size_t width(const std::string& s) {
  std::size_t n = 0;
  for (const char c : s) n += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  return n;
}
std::string pad(const std::string& s, std::size_t w, bool right) {
  const std::string fill(w > width(s) ? w - width(s) : 0, ' ');
  return right ? fill + s : s + fill;
}
}  // namespace

std::string hh_mm(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "–";
  const long long m = std::llround(seconds / 60.0);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02lld:%02lld", m / 60, m % 60);
  return buf;
}

TableRow table_row(const RunSummary& s) {
  TableRow r;
  r.run_id = s.run_id;
  r.path = s.path;
  r.condition = s.condition;
  r.duration_s = s.duration_s;
  r.distance_km = s.distance_m / 1000.0;
  r.sweeps = s.sweeps;
  r.interventions = static_cast<int>(s.interventions.size());
  r.cross_track_median_m = s.cross_track_median_m;
  r.cross_track_max_m = s.cross_track_max_m;
  r.processing_ms_median = s.processing_ms_median;
  return r;
}

std::string format_table_text(const std::vector<TableRow>& rows, bool total) {
  const auto body = cells(rows, total);
  const auto& h = headers();
  std::vector<std::size_t> w(h.size());
  for (std::size_t c = 0; c < h.size(); ++c) {
    w[c] = width(h[c]);
    for (const auto& row : body) w[c] = std::max(w[c], width(row[c]));
  }
  auto line = [&](const std::vector<std::string>& row) {
    std::string s;
    for (std::size_t c = 0; c < row.size(); ++c) s += (c ? "  " : "") + pad(row[c], w[c], numeric(c));
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s + "\n";
  };
  std::string out = line(h);
  std::size_t total_w = 0;
  for (std::size_t c = 0; c < w.size(); ++c) total_w += w[c] + (c ? 2 : 0);
  out += std::string(total_w, '-') + "\n";
  for (std::size_t i = 0; i < body.size(); ++i) {
    if (total && i + 1 == body.size()) out += std::string(total_w, '-') + "\n";
    out += line(body[i]);
  }
  return out;
}

std::string format_table_markdown(const std::vector<TableRow>& rows, bool total) {
  auto escape = [](const std::string& s) {
    std::string o;
    for (const char c : s) {
      if (c == '|') o += "\\|";
      else if (c == '\n' || c == '\r') o += ' ';
      else o += c;
    }
    return o;
  };
  const auto& h = headers();
  std::string out = "|";
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string&&.
  for (const auto& x : h) out.append(" ").append(escape(x)).append(" |");
  out += "\n|";
  for (std::size_t c = 0; c < h.size(); ++c) out += numeric(c) ? "---:|" : "---|";
  out += "\n";
  const auto body = cells(rows, total);
  for (std::size_t i = 0; i < body.size(); ++i) {
    out += "|";
    const bool bold = total && i + 1 == body.size();
    for (const auto& x : body[i]) {
      const bool strong = bold && x != "–";
      out.append(strong ? " **" : " ").append(escape(x)).append(strong ? "** |" : " |");
    }
    out += "\n";
  }
  return out;
}

}  // namespace wiln::analysis

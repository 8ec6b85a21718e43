#include "wiln/analysis/run_series.hpp"

#include <charconv>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <sstream>

#include "wiln/core/error.hpp"
#include "wiln/core/io/detail.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/core/statistics.hpp"

namespace wiln::analysis {

namespace {
// Shortest text that reads back to the same double.
std::string number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
std::string json_number(double v) { return std::isfinite(v) ? number(v) : "null"; }
std::string csv_number(double v) { return std::isnan(v) ? "nan" : number(v); }

const char* const kCsvHeader =
    "t,distance_m,cross_track_m,heading_error_rad,localization_error_m,icp_iterations,icp_residual,icp_overlap,"
    "processing_ms,cross_track_true_m,accepted,map_update_ms,local_map_points";
constexpr int kCsvFields = 13;
}  // namespace

bool Intervention::is_localization_failure() const { return cause.find("locali") != std::string::npos; }

void RunSeries::add(const SweepRecord& r) {
  auto fail = [&](const std::string& what) {
    throw Error("run " + (run_id.empty() ? std::string("?") : run_id) + ": sweep " + std::to_string(records.size()) +
                " (t = " + number(r.t) + "): " + what);
  };
  if (!std::isfinite(r.t) || !std::isfinite(r.distance)) fail("non-finite time or distance");
  if (!records.empty() && !(r.t > records.back().t)) fail("time is not after the previous sweep's");
  if (!records.empty() && r.distance < records.back().distance)
    fail("distance travelled decreases (" + number(records.back().distance) + " → " + number(r.distance) + " m)");
  for (const auto& [name, v] : {std::pair{"cross_track", r.cross_track}, std::pair{"localization_error", r.localization_error},
                                std::pair{"processing_ms", r.processing_ms}, std::pair{"cross_track_true", r.cross_track_true},
                                std::pair{"map_update_ms", r.map_update_ms}, std::pair{"local_map_points", r.local_map_points}})
    if (v < 0 || std::isinf(v)) fail(std::string(name) + " = " + number(v) + " (must be finite and ≥ 0, or NaN)");
  records.push_back(r);
}

void RunSeries::add_intervention(std::string cause, double distance_m) {
  if (cause.empty()) throw Error("run " + run_id + ": an intervention needs a cause");
  if (!std::isfinite(distance_m)) throw Error("run " + run_id + ": intervention '" + cause + "' at a non-finite distance");
  interventions.push_back({std::move(cause), distance_m});
}

void RunSeries::add_localization_stop(std::string cause, double distance_m) {
  if (cause.empty()) throw Error("run " + run_id + ": a localization stop needs a cause");
  if (!std::isfinite(distance_m))
    throw Error("run " + run_id + ": localization stop '" + cause + "' at a non-finite distance");
  localization_stops.push_back({std::move(cause), distance_m});
}

RunSummary RunSeries::summary() const {
  RunSummary s;
  s.run_id = run_id;
  s.path = path;
  s.condition = condition;
  s.sweeps = static_cast<std::int64_t>(records.size());
  s.completed = completed;
  s.interventions = interventions;
  s.localization_stops = localization_stops;
  s.collisions = collisions;
  s.goal_distance_m = goal_distance_m;
  if (records.empty()) return s;
  s.duration_s = records.back().t - records.front().t;
  s.distance_m = records.back().distance - records.front().distance;
  std::vector<double> ct, he, le, ms, ctt;
  ct.reserve(records.size());
  for (const SweepRecord& r : records) {
    ct.push_back(r.cross_track);
    ctt.push_back(r.cross_track_true);
    if (r.accepted == 0) ++s.rejected_sweeps;
    he.push_back(std::abs(r.heading_error));
    le.push_back(r.localization_error);
    ms.push_back(r.processing_ms);
  }
  s.cross_track_median_m = stats::median(ct);
  s.cross_track_max_m = stats::max(ct);
  s.cross_track_true_median_m = stats::median(ctt);
  s.cross_track_true_max_m = stats::max(ctt);
  s.heading_error_median_rad = stats::median(he);
  s.localization_error_median_m = stats::median(le);
  s.localization_error_p95_m = stats::percentile(le, 95);
  s.localization_error_max_m = stats::max(le);
  s.processing_ms_median = stats::median(ms);
  s.processing_ms_p99 = stats::percentile(ms, 99);
  return s;
}

namespace {
// Length of the well-formed UTF-8 sequence starting at text[i] (RFC 3629: no overlong forms, no surrogates, at
// most U+10FFFF), or 0 when the byte there does not start one.
std::size_t utf8_length(const std::string& text, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = b(i);
  std::size_t n = 0;
  unsigned char lo = 0x80, hi = 0xbf;  // bounds of the second byte
  if (c >= 0xc2 && c <= 0xdf) n = 2;
  else if (c >= 0xe0 && c <= 0xef) n = 3, lo = c == 0xe0 ? 0xa0 : 0x80, hi = c == 0xed ? 0x9f : 0xbf;
  else if (c >= 0xf0 && c <= 0xf4) n = 4, lo = c == 0xf0 ? 0x90 : 0x80, hi = c == 0xf4 ? 0x8f : 0xbf;
  else return 0;
  if (i + n > text.size() || b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k)
    if (b(i + k) < 0x80 || b(i + k) > 0xbf) return 0;
  return n;
}
}  // namespace

std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else if (c < 0x80) {
          out += static_cast<char>(c);
        } else if (const std::size_t n = utf8_length(text, i); n > 0) {
          out.append(text, i, n);  // well-formed UTF-8 passes through
          i += n - 1;
        } else {
          out += "\\ufffd";  // a byte that is not UTF-8 (a Latin-1 name): the replacement character, valid JSON
        }
    }
  }
  return out + "\"";
}

std::string summary_json(const RunSummary& s) {
  std::ostringstream o;
  o << "{\n";
  o << "  \"run_id\": " << json_string(s.run_id) << ",\n";
  o << "  \"path\": " << json_string(s.path) << ",\n";
  o << "  \"condition\": " << json_string(s.condition) << ",\n";
  o << "  \"duration_s\": " << json_number(s.duration_s) << ",\n";
  o << "  \"distance_m\": " << json_number(s.distance_m) << ",\n";
  o << "  \"sweeps\": " << s.sweeps << ",\n";
  o << "  \"completed\": " << (s.completed ? "true" : "false") << ",\n";
  auto events = [&](const char* key, const std::vector<Intervention>& v) {
    o << "  \"" << key << "\": [";
    for (std::size_t i = 0; i < v.size(); ++i)
      o << (i ? ", " : "") << "{\"cause\": " << json_string(v[i].cause)
        << ", \"distance_m\": " << json_number(v[i].distance_m) << "}";
    o << "],\n";
  };
  events("interventions", s.interventions);
  events("localization_stops", s.localization_stops);
  o << "  \"collisions\": " << s.collisions << ",\n";
  o << "  \"cross_track_median_m\": " << json_number(s.cross_track_median_m) << ",\n";
  o << "  \"cross_track_max_m\": " << json_number(s.cross_track_max_m) << ",\n";
  o << "  \"cross_track_true_median_m\": " << json_number(s.cross_track_true_median_m) << ",\n";
  o << "  \"cross_track_true_max_m\": " << json_number(s.cross_track_true_max_m) << ",\n";
  o << "  \"rejected_sweeps\": " << s.rejected_sweeps << ",\n";
  o << "  \"heading_error_median_rad\": " << json_number(s.heading_error_median_rad) << ",\n";
  o << "  \"localization_error_median_m\": " << json_number(s.localization_error_median_m) << ",\n";
  o << "  \"localization_error_p95_m\": " << json_number(s.localization_error_p95_m) << ",\n";
  o << "  \"localization_error_max_m\": " << json_number(s.localization_error_max_m) << ",\n";
  o << "  \"processing_ms_median\": " << json_number(s.processing_ms_median) << ",\n";
  o << "  \"processing_ms_p99\": " << json_number(s.processing_ms_p99) << ",\n";
  o << "  \"goal_distance_m\": " << json_number(s.goal_distance_m) << "\n";
  o << "}\n";
  return o.str();
}

void write_summary_json(const std::filesystem::path& file, const RunSummary& s) {
  io::write_text_atomic(file, summary_json(s));
}

void write_series_csv(const std::filesystem::path& file, const RunSeries& series) {
  std::string out = std::string(kCsvHeader) + "\n";
  for (const SweepRecord& r : series.records) {
    out += number(r.t) + ',' + number(r.distance) + ',' + csv_number(r.cross_track) + ',' +
           csv_number(r.heading_error) + ',' + csv_number(r.localization_error) + ',' +
           std::to_string(r.icp_iterations) + ',' + csv_number(r.icp_residual) + ',' + csv_number(r.icp_overlap) +
           ',' + csv_number(r.processing_ms) + ',' + csv_number(r.cross_track_true) + ',' +
           std::to_string(r.accepted) + ',' + csv_number(r.map_update_ms) + ',' + csv_number(r.local_map_points) + '\n';
  }
  io::write_text_atomic(file, out);
}

RunSeries read_series_csv(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileError::whole(file.string(), "cannot open");
  std::string line;
  std::uint64_t n = 0;
  auto strip = [](std::string& l) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
  };
  if (!std::getline(in, line)) throw FileError::whole(file.string(), "empty file (no header)");
  ++n;
  strip(line);
  if (line != kCsvHeader) throw FileError::at_line(file.string(), n, "header is not '" + std::string(kCsvHeader) + "'");
  RunSeries s;
  s.run_id = file.stem().string();
  std::vector<std::string_view> fields;
  while (std::getline(in, line)) {
    ++n;
    strip(line);
    if (line.empty()) continue;
    fields.clear();
    std::string_view rest(line);
    while (true) {
      const auto comma = rest.find(',');
      fields.push_back(rest.substr(0, comma));
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
    if (fields.size() != static_cast<std::size_t>(kCsvFields))
      throw FileError::at_line(file.string(), n, std::to_string(fields.size()) + " fields, expected " +
                                                     std::to_string(kCsvFields) + " (truncated line?)");
    double v[kCsvFields];
    for (int i = 0; i < kCsvFields; ++i)
      if (!io::detail::parse_double(fields[i], v[i]))
        throw FileError::at_line(file.string(), n, "field " + std::to_string(i + 1) + " is not a number: " +
                                                       io::detail::quote(fields[i]));
    if (!(v[5] == std::floor(v[5]) && v[5] >= -1 && v[5] < 1e9))
      throw FileError::at_line(file.string(), n, "icp_iterations is not an integer ≥ -1");
    if (!(v[10] == -1 || v[10] == 0 || v[10] == 1))
      throw FileError::at_line(file.string(), n, "accepted is not -1, 0 or 1");
    SweepRecord r{v[0], v[1], v[2], v[3], v[4], static_cast<int>(v[5]), v[6], v[7], v[8],
                  v[9], static_cast<int>(v[10]), v[11], v[12]};
    try {
      s.add(r);
    } catch (const Error& e) {
      throw FileError::at_line(file.string(), n, e.what());
    }
  }
  if (in.bad()) throw FileError::whole(file.string(), "read error");
  return s;
}

}  // namespace wiln::analysis

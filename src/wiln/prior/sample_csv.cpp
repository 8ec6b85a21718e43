#include "wiln/prior/sample_csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>

#include "wiln/core/error.hpp"

namespace wiln::prior {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  while (true) {
    const size_t c = line.find(',', start);
    out.push_back(trim(line.substr(start, c == std::string_view::npos ? std::string_view::npos : c - start)));
    if (c == std::string_view::npos) break;
    start = c + 1;
  }
  return out;
}

std::optional<double> to_number(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

std::string lower(std::string_view s) {
  std::string r(s);
  std::transform(r.begin(), r.end(), r.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return r;
}

// One parsed table: named columns (lower case) and numeric rows with their file line numbers.
struct Table {
  std::vector<std::string> header;  // empty: positional layout
  std::vector<std::vector<double>> rows;
  std::vector<std::uint64_t> lines;
  int column(const std::vector<std::string>& names) const {
    for (const auto& n : names) {
      const auto it = std::find(header.begin(), header.end(), n);
      if (it != header.end()) return static_cast<int>(it - header.begin());
    }
    return -1;
  }
};

Table parse_table(const std::string& text, const std::string& name) {
  Table t;
  std::size_t ncols = 0;
  std::uint64_t lineno = 0;
  std::size_t pos = 0;
  bool first = true;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::string_view line =
        trim(std::string_view(text).substr(pos, nl == std::string::npos ? std::string::npos : nl - pos));
    pos = nl == std::string::npos ? text.size() : nl + 1;
    ++lineno;
    if (line.empty()) continue;
    const auto cells = split(line);
    if (first) {
      first = false;
      ncols = cells.size();
      bool numeric = true;
      for (auto c : cells) numeric = numeric && to_number(c).has_value();
      if (!numeric) {
        for (auto c : cells) t.header.push_back(lower(c));
        continue;
      }
    }
    if (cells.size() != ncols)
      throw FileError::at_line(name, lineno,
                               "expected " + std::to_string(ncols) + " columns, found " + std::to_string(cells.size()) +
                                   (cells.size() < ncols ? " (truncated line?)" : ""));
    std::vector<double> row(ncols);
    for (std::size_t i = 0; i < ncols; ++i) {
      const auto v = to_number(cells[i]);
      const std::string col = t.header.empty() ? "column " + std::to_string(i + 1) : "column '" + t.header[i] + "'";
      if (!v) throw FileError::at_line(name, lineno, col + ": '" + std::string(cells[i]) + "' is not a number");
      if (!std::isfinite(*v)) throw FileError::at_line(name, lineno, col + ": non-finite value '" + std::string(cells[i]) + "'");
      row[i] = *v;
    }
    t.rows.push_back(std::move(row));
    t.lines.push_back(lineno);
  }
  if (t.rows.empty()) throw FileError::whole(name, "no data rows");
  return t;
}

// Column indices for `names` (alternatives per column); throws naming the missing column.
std::vector<int> columns(const Table& t, const std::vector<std::vector<std::string>>& names, const std::string& file,
                         const char* layout) {
  std::vector<int> idx;
  for (const auto& alts : names) {
    const int c = t.column(alts);
    if (c < 0) throw FileError::at_line(file, 1, std::string(layout) + " layout: no column named '" + alts.front() + "'");
    idx.push_back(c);
  }
  return idx;
}

void check_time(const Table& t, std::size_t r, int tc, const std::string& name) {
  if (r == 0) return;
  const double a = t.rows[r - 1][static_cast<std::size_t>(tc)], b = t.rows[r][static_cast<std::size_t>(tc)];
  if (b > a) return;
  char buf[200];
  std::snprintf(buf, sizeof buf, "time %.9g s is %s the previous sample's (%.9g s, line %llu)", b,
                b == a ? "a duplicate of" : "before", a, static_cast<unsigned long long>(t.lines[r - 1]));
  throw FileError::at_line(name, t.lines[r], buf);
}

const std::vector<std::string> kTime = {"time", "t", "stamp", "timestamp"};

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError::whole(path.string(), "cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

std::vector<ImuSample> parse_imu_csv(const std::string& text, const std::string& name) {
  const Table t = parse_table(text, name);
  std::vector<int> c;
  if (t.header.empty()) {
    if (t.rows.front().size() != 7)
      throw FileError::at_line(name, t.lines.front(), "plain IMU layout needs 7 columns (t wx wy wz ax ay az), found " +
                                                          std::to_string(t.rows.front().size()));
    c = {0, 1, 2, 3, 4, 5, 6};
  } else {
    c = columns(t, {kTime, {"wx", "gx"}, {"wy", "gy"}, {"wz", "gz"}, {"ax"}, {"ay"}, {"az"}}, name, "IMU");
  }
  std::vector<ImuSample> out(t.rows.size());
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    auto at = [&](int i) { return row[static_cast<std::size_t>(c[static_cast<std::size_t>(i)])]; };
    check_time(t, r, c[0], name);
    out[r].t = at(0);
    out[r].gyro = {at(1), at(2), at(3)};
    out[r].accel = {at(4), at(5), at(6)};
  }
  return out;
}

WheelData parse_wheels_csv(const std::string& text, const std::string& name) {
  const Table t = parse_table(text, name);
  WheelData out;
  const std::vector<std::string> left = {"vell", "left", "v_left"}, right = {"velr", "right", "v_right"};
  if (t.header.empty()) {
    if (t.rows.front().size() != 3)
      throw FileError::at_line(name, t.lines.front(), "plain wheel layout needs 3 columns (t v_left v_right), found " +
                                                          std::to_string(t.rows.front().size()));
  }
  const bool body = !t.header.empty() && t.column(left) < 0 && t.column({"vx", "v"}) >= 0;
  if (body) {
    const auto c = columns(t, {kTime, {"vx", "v"}, {"wz", "w", "omega"}}, name, "body-velocity");
    const int vy = t.column({"vy"}), vz = t.column({"vz"});
    for (std::size_t r = 0; r < t.rows.size(); ++r) {
      const auto& row = t.rows[r];
      check_time(t, r, c[0], name);
      BodyVelocity b;
      b.t = row[static_cast<std::size_t>(c[0])];
      b.linear = {row[static_cast<std::size_t>(c[1])], vy >= 0 ? row[static_cast<std::size_t>(vy)] : 0.0,
                  vz >= 0 ? row[static_cast<std::size_t>(vz)] : 0.0};
      b.yaw_rate = row[static_cast<std::size_t>(c[2])];
      out.body.push_back(b);
    }
    return out;
  }
  const std::vector<int> c = t.header.empty() ? std::vector<int>{0, 1, 2} : columns(t, {kTime, left, right}, name, "wheel");
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    check_time(t, r, c[0], name);
    out.wheels.push_back({row[static_cast<std::size_t>(c[0])], row[static_cast<std::size_t>(c[1])],
                          row[static_cast<std::size_t>(c[2])]});
  }
  return out;
}

std::vector<ImuSample> read_imu_csv(const std::filesystem::path& path) { return parse_imu_csv(slurp(path), path.string()); }
WheelData read_wheels_csv(const std::filesystem::path& path) { return parse_wheels_csv(slurp(path), path.string()); }

}  // namespace wiln::prior

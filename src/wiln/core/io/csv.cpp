// CSV / whitespace text reader: with a header row (names mapped like every other format) or without
// (columns by count: 2 = x y with z = 0, 3 = x y z, 6 = x y z nx ny nz, else x y z then col3, col4, ...).
// Separators: commas (or semicolons) with optional blanks around them — libpointmatcher writes " , " — or
// runs of blanks. Every row must have as many fields as the first; a ragged row is an error naming its line.
#include "wiln/core/io/detail.hpp"

namespace wiln::io::detail {
namespace {

bool skippable(std::string_view line) {
  const std::string_view t = trim(line);
  return t.empty() || t.front() == '#';
}

// Splits one row; returns false when a comma-separated row has an empty field.
bool split_row(std::string_view line, std::vector<std::string_view>& out) {
  if (line.find_first_of(",;") == std::string_view::npos) {
    split_ws(line, out);
    return true;
  }
  out.clear();
  std::size_t b = 0;
  while (true) {
    const std::size_t e = line.find_first_of(",;", b);
    const std::string_view f = trim(line.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b));
    if (f.empty()) return false;
    out.push_back(f);
    if (e == std::string_view::npos) return true;
    b = e + 1;
  }
}

std::string_view unquote(std::string_view s) {
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front())
    return s.substr(1, s.size() - 2);
  return s;
}

}  // namespace

PointCloud read_csv(std::string_view data, const std::string& name, const ReadOptions& opt, ReadStats* stats) {
  if (data.empty()) throw FileError::whole(name, "empty file");
  TextCursor cur(data, name);
  std::string_view line;
  std::vector<std::string_view> tok;

  // First meaningful line: header when any field is not a number.
  bool found = false;
  while (cur.next_line(line))
    if (!skippable(line)) {
      found = true;
      break;
    }
  if (!found) throw FileError::whole(name, "no data rows (only blank or comment lines)");
  if (!split_row(line, tok)) cur.fail("empty field");
  bool header = false;
  for (auto t : tok) {
    double v;
    if (!parse_double(t, v)) header = true;
  }
  const std::size_t ncols = tok.size();
  CloudBuilder b(name);
  TextCursor data_start = cur;  // rows start after the header, or at the first line when there is none
  if (header) {
    for (auto t : tok) b.add(unquote(t));
  } else {
    // Rewind so the first line is parsed as data.
    data_start = TextCursor(data, name);
    if (ncols == 1) cur.fail("a single column: expected at least x and y");
    b.add("x");
    b.add("y");
    if (ncols == 6) {
      b.add("z");
      b.add("nx");
      b.add("ny");
      b.add("nz");
    } else if (ncols >= 3) {
      b.add("z");
      for (std::size_t c = 3; c < ncols; ++c) b.add("col" + std::to_string(c));
    }
  }

  // Count rows first so the cloud is allocated once.
  std::uint64_t rows = 0;
  {
    TextCursor c = data_start;
    while (c.next_line(line))
      if (!skippable(line)) ++rows;
  }
  b.allocate(static_cast<PointCloud::Index>(rows), /*allow_2d=*/true);

  cur = data_start;
  PointCloud::Index i = 0;
  while (cur.next_line(line)) {
    if (skippable(line)) continue;
    if (!split_row(line, tok)) cur.fail("empty field");
    if (tok.size() != ncols)
      cur.fail("row has " + std::to_string(tok.size()) + " fields, expected " + std::to_string(ncols) +
               (header ? " (as in the header)" : " (as in the first row)"));
    for (std::size_t c = 0; c < ncols; ++c) {
      double v;
      if (!parse_double(tok[c], v)) cur.fail("bad number " + quote(tok[c]) + " in column " + std::to_string(c + 1));
      b.set(static_cast<int>(c), i, v);
    }
    ++i;
  }
  return b.finish(opt, stats);
}

}  // namespace wiln::io::detail

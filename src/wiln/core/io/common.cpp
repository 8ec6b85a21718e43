// Shared reader machinery: number parsing, cursors, and the field-name mapping of CloudBuilder.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "wiln/core/io/detail.hpp"

namespace wiln::io::detail {

bool parse_double(std::string_view tok, double& out) {
  if (tok.empty()) return false;
  // from_chars rejects a leading '+', which printf("%+g") and some exporters emit.
  if (tok[0] == '+' && tok.size() > 1 && tok[1] != '-' && tok[1] != '+') tok.remove_prefix(1);
  const char* b = tok.data();
  const char* e = b + tok.size();
  double v = 0.0;
  const auto r = std::from_chars(b, e, v, std::chars_format::general);
  if (r.ec != std::errc() || r.ptr != e) return false;
  out = v;
  return true;
}

bool parse_u64(std::string_view tok, std::uint64_t& out) {
  if (tok.empty()) return false;
  if (tok[0] == '+') tok.remove_prefix(1);
  const char* b = tok.data();
  const char* e = b + tok.size();
  std::uint64_t v = 0;
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || r.ptr != e) return false;
  out = v;
  return true;
}

float to_float(double v) {
  constexpr double kMax = std::numeric_limits<float>::max();
  if (v > kMax) return std::numeric_limits<float>::infinity();
  if (v < -kMax) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);  // NaN converts fine
}

std::string lower(std::string_view s) {
  std::string o(s);
  for (char& c : o)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return o;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

void split_ws(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (i < n) {
    while (i < n && is_space(line[i])) ++i;
    if (i >= n) break;
    const std::size_t b = i;
    while (i < n && !is_space(line[i])) ++i;
    out.push_back(line.substr(b, i - b));
  }
}

std::string quote(std::string_view tok) {
  std::string o = "'";
  const std::size_t n = std::min<std::size_t>(tok.size(), 40);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(tok[i]);
    if (c >= 0x20 && c < 0x7f) {
      o += static_cast<char>(c);
    } else {
      static const char* hex = "0123456789abcdef";
      o += "\\x";
      o += hex[c >> 4];
      o += hex[c & 15];
    }
  }
  if (tok.size() > n) o += "...";
  return o + "'";
}

// ---- TextCursor ----
bool TextCursor::next_line(std::string_view& line) {
  if (pos_ >= data_.size()) {
    last_line_ = cur_line_;  // messages name the line that is missing
    return false;
  }
  const std::size_t nl = data_.find('\n', pos_);
  const std::size_t end = nl == std::string_view::npos ? data_.size() : nl;
  line = data_.substr(pos_, end - pos_);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  last_line_ = cur_line_;
  pos_ = nl == std::string_view::npos ? data_.size() : nl + 1;
  if (nl != std::string_view::npos) ++cur_line_;
  return true;
}

bool TextCursor::next_token(std::string_view& tok) {
  const std::size_t n = data_.size();
  std::size_t i = pos_;
  while (i < n && is_space(data_[i])) {
    if (data_[i] == '\n') ++cur_line_;
    ++i;
  }
  if (i >= n) {
    pos_ = n;
    return false;
  }
  const std::size_t b = i;
  while (i < n && !is_space(data_[i])) ++i;
  tok = data_.substr(b, i - b);
  pos_ = i;
  last_line_ = cur_line_;
  return true;
}

std::string_view TextCursor::need_token(const char* what) {
  std::string_view t;
  if (!next_token(t)) {
    last_line_ = cur_line_;
    fail(std::string("unexpected end of file: expected ") + what);
  }
  return t;
}

double TextCursor::need_double(const char* what) {
  const std::string_view t = need_token(what);
  double v;
  if (!parse_double(t, v)) fail("bad number " + quote(t) + " (expected " + what + ")");
  return v;
}

std::uint64_t TextCursor::need_u64(const char* what) {
  const std::string_view t = need_token(what);
  std::uint64_t v;
  if (!parse_u64(t, v)) fail("bad count " + quote(t) + " (expected " + what + ")");
  return v;
}

bool TextCursor::only_space_left() {
  while (pos_ < data_.size() && is_space(data_[pos_])) {
    if (data_[pos_] == '\n') ++cur_line_;
    ++pos_;
  }
  last_line_ = cur_line_;
  return pos_ >= data_.size();
}

// ---- scalars ----
std::size_t size_of(Scalar t) {
  switch (t) {
    case Scalar::I8: case Scalar::U8: return 1;
    case Scalar::I16: case Scalar::U16: return 2;
    case Scalar::I32: case Scalar::U32: case Scalar::F32: return 4;
    case Scalar::I64: case Scalar::U64: case Scalar::F64: return 8;
  }
  return 1;
}
bool is_integer(Scalar t) { return t != Scalar::F32 && t != Scalar::F64; }

void check_count(const std::string& name, std::uint64_t count, std::uint64_t min_bytes_per_point,
                 std::uint64_t available, std::uint64_t where, bool text, const char* what) {
  const std::uint64_t per = std::max<std::uint64_t>(min_bytes_per_point, 1);
  if (count > available / per) {
    const std::string msg = std::string(what) + " promises " + std::to_string(count) + " points, but only " +
                            std::to_string(available) + " bytes follow (at least " + std::to_string(per) +
                            " needed per point)";
    throw text ? FileError::at_line(name, where, msg) : FileError::at_byte(name, where, msg);
  }
}

// ---- CloudBuilder ----
int CloudBuilder::add(std::string_view name, int count, TimeUnit unit) {
  const int first = slots();
  decls_.push_back(Decl{std::string(name), count, unit});
  for (int c = 0; c < count; ++c) slot_decl_.push_back(static_cast<int>(decls_.size()) - 1);
  return first;
}

int CloudBuilder::add_as(std::string_view target, int count, bool is_direction) {
  const int first = add(target, count);
  decls_.back().explicit_target = true;
  decls_.back().is_direction = is_direction;
  return first;
}

int CloudBuilder::add_skip(int count) {
  const int first = add("", count);
  decls_.back().skip = true;
  return first;
}

namespace {
bool is_direction_name(std::string_view n) {
  return n == descriptor::kNormals || n == descriptor::kObservationDirection;
}
// "name_12" → ("name", 12)
std::optional<std::pair<std::string, int>> split_index(const std::string& n) {
  const std::size_t u = n.rfind('_');
  if (u == std::string::npos || u == 0 || u + 1 >= n.size() || n.size() - u > 4) return std::nullopt;
  int k = 0;
  for (std::size_t i = u + 1; i < n.size(); ++i) {
    if (n[i] < '0' || n[i] > '9') return std::nullopt;
    k = k * 10 + (n[i] - '0');
  }
  if (n[u + 1] == '0' && n.size() - u > 2) return std::nullopt;  // "a_01" is not an index
  return std::make_pair(n.substr(0, u), k);
}
}  // namespace

void CloudBuilder::allocate(PointCloud::Index n, bool allow_2d) {
  // Per declaration component: where it goes.
  struct Target {
    int axis = -1;  // 0..2 position
    bool time = false;
    std::string desc;  // descriptor name (empty: skip)
    int comp = 0;
  };
  std::vector<std::vector<Target>> targets(decls_.size());
  struct DescInfo {
    std::string name;
    int dim;
    bool dir;
  };
  std::vector<DescInfo> descs;
  auto add_desc = [&](const std::string& nm, int dim, bool dir) {
    for (const auto& d : descs)
      if (d.name == nm) throw FileError::whole(file_, "two fields map to the same descriptor '" + nm + "'");
    descs.push_back({nm, dim, dir});
  };

  // Pass 1: well-known single-component names.
  int axis_decl[3] = {-1, -1, -1};
  int normal_decl[3] = {-1, -1, -1};
  int intensity_decl = -1, time_decl = -1, ring_decl = -1;
  for (std::size_t i = 0; i < decls_.size(); ++i) {
    const Decl& d = decls_[i];
    if (d.skip || d.explicit_target || d.count != 1) continue;
    const std::string l = lower(d.name);
    const int di = static_cast<int>(i);
    auto claim = [&](int& slot) {
      if (slot >= 0) return false;
      slot = di;
      return true;
    };
    if (l == "x" || l == "y" || l == "z") {
      int& s = axis_decl[l[0] - 'x'];
      if (s >= 0) throw FileError::whole(file_, "field '" + d.name + "' appears twice");
      s = di;
    } else if (l == "nx" || l == "ny" || l == "nz") {
      claim(normal_decl[l[1] - 'x']);
    } else if (l == "normal_x" || l == "normal_y" || l == "normal_z") {
      claim(normal_decl[l[7] - 'x']);
    } else if (l == "intensity" || l == "scalar_intensity" || l == "reflectance" || l == "intensities") {
      // The exact canonical name wins over an alias, so that a cloud we wrote reads back unchanged.
      if (l == "intensity" && intensity_decl >= 0 && lower(decls_[static_cast<std::size_t>(intensity_decl)].name) != "intensity")
        intensity_decl = di;
      else
        claim(intensity_decl);
    } else if (l == "time" || l == "t" || l == "timestamp") {
      if (l == "time" && time_decl >= 0 && lower(decls_[static_cast<std::size_t>(time_decl)].name) != "time")
        time_decl = di;
      else
        claim(time_decl);
    } else if (l == "ring") {
      claim(ring_decl);
    }
  }
  if (axis_decl[0] < 0 || axis_decl[1] < 0 || (axis_decl[2] < 0 && !allow_2d)) {
    std::string missing;
    for (int a = 0; a < 3; ++a)
      if (axis_decl[a] < 0) missing += std::string(missing.empty() ? "" : ", ") + static_cast<char>('x' + a);
    throw FileError::whole(file_, "no " + missing + " field (x, y and z are required)");
  }
  const bool normals = normal_decl[0] >= 0 && normal_decl[1] >= 0 && normal_decl[2] >= 0;

  // Pass 2: name_0..name_{k-1} groups among the remaining single-component fields.
  std::vector<char> claimed(decls_.size(), 0);
  for (int a = 0; a < 3; ++a)
    if (axis_decl[a] >= 0) claimed[static_cast<std::size_t>(axis_decl[a])] = 1;
  if (normals)
    for (int a = 0; a < 3; ++a) claimed[static_cast<std::size_t>(normal_decl[a])] = 1;
  for (int s : {intensity_decl, time_decl, ring_decl})
    if (s >= 0) claimed[static_cast<std::size_t>(s)] = 1;
  std::map<std::string, std::vector<std::pair<int, int>>> groups;  // base → (index, decl)
  std::vector<std::string> plain_names;
  for (std::size_t i = 0; i < decls_.size(); ++i) {
    const Decl& d = decls_[i];
    if (claimed[i] || d.skip) continue;
    plain_names.push_back(d.name);
    if (d.explicit_target || d.count != 1) continue;
    if (auto si = split_index(d.name)) groups[si->first].push_back({si->second, static_cast<int>(i)});
  }
  std::vector<int> group_of(decls_.size(), -1);  // decl → component index in its group
  std::map<int, std::pair<std::string, int>> group_head;  // first decl of a group → (name, dim)
  for (auto& [base, members] : groups) {
    if (members.size() < 2) continue;
    if (std::find(plain_names.begin(), plain_names.end(), base) != plain_names.end()) continue;
    std::sort(members.begin(), members.end());
    bool contiguous = true;
    for (std::size_t k = 0; k < members.size(); ++k) contiguous = contiguous && members[k].first == static_cast<int>(k);
    if (!contiguous) continue;
    int head = members.front().second;
    for (auto& m : members) head = std::min(head, m.second);
    group_head[head] = {base, static_cast<int>(members.size())};
    for (auto& m : members) group_of[static_cast<std::size_t>(m.second)] = m.first;
  }

  // Pass 3: targets, descriptors in file order of first appearance.
  for (std::size_t i = 0; i < decls_.size(); ++i) {
    const Decl& d = decls_[i];
    auto& t = targets[i];
    t.resize(static_cast<std::size_t>(d.count));
    if (d.skip) continue;
    const int di = static_cast<int>(i);
    if (d.explicit_target) {
      add_desc(d.name, d.count, d.is_direction);
      for (int c = 0; c < d.count; ++c) t[static_cast<std::size_t>(c)] = Target{-1, false, d.name, c};
      continue;
    }
    bool done = false;
    for (int a = 0; a < 3; ++a)
      if (axis_decl[a] == di) {
        t[0].axis = a;
        done = true;
      }
    if (done) continue;
    if (normals) {
      for (int a = 0; a < 3; ++a)
        if (normal_decl[a] == di) {
          t[0] = Target{-1, false, std::string(descriptor::kNormals), a};
          done = true;
        }
      if (done) {
        const int first = std::min({normal_decl[0], normal_decl[1], normal_decl[2]});
        if (first == di) add_desc(std::string(descriptor::kNormals), 3, true);
        continue;
      }
    }
    if (di == intensity_decl) {
      add_desc(std::string(descriptor::kIntensity), 1, false);
      t[0] = Target{-1, false, std::string(descriptor::kIntensity), 0};
      continue;
    }
    if (di == ring_decl) {
      add_desc(std::string(descriptor::kRing), 1, false);
      t[0] = Target{-1, false, std::string(descriptor::kRing), 0};
      continue;
    }
    if (di == time_decl) {
      add_desc(std::string(descriptor::kTime), 1, false);
      t[0].time = true;
      has_time_ = true;
      time_unit_ = d.unit;
      continue;
    }
    if (group_of[i] >= 0) {
      // The group's descriptor is created at its first member in file order.
      std::string base = split_index(d.name)->first;
      if (auto it = group_head.find(di); it != group_head.end())
        add_desc(it->second.first, it->second.second, is_direction_name(it->second.first));
      t[0] = Target{-1, false, base, group_of[i]};
      continue;
    }
    const bool dir = d.count == 3 && is_direction_name(d.name);
    const std::string nm = (d.count == 3 && (lower(d.name) == "normals" || lower(d.name) == "normal"))
                               ? std::string(descriptor::kNormals)
                               : d.name;
    add_desc(nm, d.count, dir || nm == descriptor::kNormals);
    for (int c = 0; c < d.count; ++c) t[static_cast<std::size_t>(c)] = Target{-1, false, nm, c};
  }

  cloud_ = PointCloud(n);
  for (const auto& d : descs) cloud_.add_descriptor(d.name, d.dim, 0.0f, d.dir);
  if (axis_decl[2] < 0 && n > 0) cloud_.points().row(2).setZero();  // n > 0: Eigen offsets a null buffer
  if (has_time_) time_.assign(static_cast<std::size_t>(n), 0.0);

  slots_.assign(slot_decl_.size(), Slot{});
  // An empty cloud has null buffers: offsetting them is undefined, and set() is never called anyway.
  if (n == 0) return;
  std::vector<int> comp_seen(decls_.size(), 0);
  for (std::size_t s = 0; s < slot_decl_.size(); ++s) {
    const std::size_t di = static_cast<std::size_t>(slot_decl_[s]);
    const Target& t = targets[di][static_cast<std::size_t>(comp_seen[di]++)];
    Slot& sl = slots_[s];
    if (t.axis >= 0) {
      sl.f = cloud_.points().data() + t.axis;
      sl.stride = 3;
    } else if (t.time) {
      sl.d = time_.data();
    } else if (!t.desc.empty()) {
      Descriptor* d = cloud_.find(t.desc);
      sl.f = d->data.data() + t.comp;
      sl.stride = d->data.rows();
    }
  }
}

PointCloud CloudBuilder::finish(const ReadOptions& opt, ReadStats* stats, double header_stamp) {
  cloud_.stamp = header_stamp;
  if (has_time_ && !time_.empty()) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (double v : time_)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    double scale = time_unit_ == TimeUnit::Nanoseconds ? 1e-9 : 1.0;
    // 1e15 s is 30 million years: such a "seconds" field can only hold nanoseconds.
    if (scale == 1.0 && std::isfinite(hi) && std::max(std::abs(lo), std::abs(hi)) > 1e15) scale = 1e-9;
    double origin = 0.0;
    // Absolute times would lose their sub-millisecond part in float (a Unix stamp: everything below ~100 s; a
    // sensor's uptime clock of an hour: 0.24 ms). No per-point offset within a sweep comes near 100 s, so a field
    // beyond that holds absolute times: the earliest becomes the cloud's stamp and the descriptor holds offsets.
    if (std::isfinite(lo) && lo * scale > 100.0) {
      origin = lo;
      cloud_.stamp = lo * scale;
    }
    auto row = cloud_.descriptor(descriptor::kTime).row(0);
    for (std::size_t i = 0; i < time_.size(); ++i) row(static_cast<Eigen::Index>(i)) = to_float((time_[i] - origin) * scale);
  }
  ReadStats st;
  st.points_in_file = cloud_.size();
  if (!opt.keep_invalid) {
    const auto c = cloud_.drop_invalid(true);
    st.dropped_non_finite = c.non_finite;
    st.dropped_zero = c.zero;
  }
  if (stats) *stats = st;
  return std::move(cloud_);
}

std::string binary_float_records(const std::string& header, const PointCloud& cloud) {
  std::size_t floats = 3;
  for (const auto& d : cloud.descriptors()) floats += static_cast<std::size_t>(d.dim());
  std::string out;
  out.reserve(header.size() + floats * 4 * static_cast<std::size_t>(cloud.size()));
  out += header;
  const auto& P = cloud.points();
  for (PointCloud::Index i = 0; i < cloud.size(); ++i) {
    for (int a = 0; a < 3; ++a) put_le(out, P(a, i));
    for (const auto& d : cloud.descriptors())
      for (int k = 0; k < d.dim(); ++k) put_le(out, d.data(k, i));
  }
  return out;
}

}  // namespace wiln::io::detail

#include "wiln/core/config.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "wiln/core/error.hpp"

namespace wiln::config {

namespace {
std::string mark_text(const YAML::Mark& m) {
  if (m.is_null()) return "";
  return " (line " + std::to_string(m.line + 1) + ", column " + std::to_string(m.column + 1) + ")";
}

// A key that is missing or null takes its default. (A default-constructed YAML::Node is a defined null.)
bool absent(const YAML::Node& n) { return !n.IsDefined() || n.IsNull(); }

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}
}  // namespace

YAML::Node load_file(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open configuration file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": YAML syntax error: " + e.msg + mark_text(e.mark));
  }
}

YAML::Node load_string(const std::string& text, const std::string& origin) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ": YAML syntax error: " + e.msg + mark_text(e.mark));
  }
}

Section::Section(YAML::Node node, std::string path) : node_(std::move(node)), path_(std::move(path)) {
  if (present() && !node_.IsMap())
    throw ConfigError("config: '" + (path_.empty() ? std::string("<root>") : path_) + "' must be a mapping" +
                      mark_text(node_.Mark()));
}

std::string Section::key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

// Lookups go through a const node: yaml-cpp's non-const operator[] inserts the key it is asked for.
bool Section::has(const std::string& key) const {
  if (!present()) return false;
  const YAML::Node& cn = node_;
  const YAML::Node n = cn[key];
  return n.IsDefined() && !n.IsNull();
}

YAML::Node Section::get(const std::string& key) {
  read_.insert(key);
  if (!present()) return YAML::Node();
  const YAML::Node& cn = node_;
  const YAML::Node n = cn[key];
  if (!n.IsDefined() || n.IsNull()) return YAML::Node();
  return n;
}

double Section::number(const std::string& key, double fallback, double min, double max) {
  const YAML::Node n = get(key);
  if (absent(n)) return fallback;
  double v = 0;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    throw ConfigError("config: '" + key_path(key) + "' must be a number" + mark_text(n.Mark()));
  }
  if (!std::isfinite(v) || v < min || v > max) {
    std::ostringstream os;
    os << "config: '" << key_path(key) << "' = " << v << " is out of range [" << min << ", " << max << "]"
       << mark_text(n.Mark());
    throw ConfigError(os.str());
  }
  return v;
}

int Section::integer(const std::string& key, int fallback, int min, int max) {
  const YAML::Node n = get(key);
  if (absent(n)) return fallback;
  long long v = 0;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    v = n.as<long long>();
  } catch (const YAML::Exception&) {
    throw ConfigError("config: '" + key_path(key) + "' must be an integer" + mark_text(n.Mark()));
  }
  if (v < min || v > max)
    throw ConfigError("config: '" + key_path(key) + "' = " + std::to_string(v) + " is out of range [" +
                      std::to_string(min) + ", " + std::to_string(max) + "]" + mark_text(n.Mark()));
  return static_cast<int>(v);
}

bool Section::flag(const std::string& key, bool fallback) {
  const YAML::Node n = get(key);
  if (absent(n)) return fallback;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    const std::string s = n.Scalar();
    if (s == "0") return false;
    if (s == "1") return true;
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    throw ConfigError("config: '" + key_path(key) + "' must be true or false" + mark_text(n.Mark()));
  }
}

std::string Section::text(const std::string& key, const std::string& fallback, const std::vector<std::string>& allowed) {
  const YAML::Node n = get(key);
  std::string v = fallback;
  if (!absent(n)) {
    if (!n.IsScalar()) throw ConfigError("config: '" + key_path(key) + "' must be a string" + mark_text(n.Mark()));
    v = n.Scalar();
  }
  if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw ConfigError("config: '" + key_path(key) + "' = '" + v + "' is not one of: " + list +
                      (!absent(n) ? mark_text(n.Mark()) : ""));
  }
  return v;
}

std::vector<double> Section::numbers(const std::string& key, const std::vector<double>& fallback, size_t size) {
  const YAML::Node n = get(key);
  if (absent(n)) return fallback;
  if (!n.IsSequence()) throw ConfigError("config: '" + key_path(key) + "' must be a list of numbers" + mark_text(n.Mark()));
  std::vector<double> v;
  for (const auto& e : n) {
    try {
      v.push_back(e.as<double>());
    } catch (const YAML::Exception&) {
      throw ConfigError("config: '" + key_path(key) + "' must be a list of numbers" + mark_text(e.Mark()));
    }
    if (!std::isfinite(v.back())) throw ConfigError("config: '" + key_path(key) + "' holds a non-finite value");
  }
  if (size != 0 && v.size() != size)
    throw ConfigError("config: '" + key_path(key) + "' must hold " + std::to_string(size) + " numbers, not " +
                      std::to_string(v.size()) + mark_text(n.Mark()));
  return v;
}

Section Section::child(const std::string& key) { return Section(get(key), key_path(key)); }

std::vector<Section> Section::list(const std::string& key) {
  const YAML::Node n = get(key);
  std::vector<Section> out;
  if (absent(n)) return out;
  if (!n.IsSequence()) throw ConfigError("config: '" + key_path(key) + "' must be a list" + mark_text(n.Mark()));
  size_t i = 0;
  for (const auto& e : n) out.emplace_back(e, key_path(key) + "[" + std::to_string(i++) + "]");
  return out;
}

YAML::Node Section::raw(const std::string& key) { return get(key); }

void Section::finish() const {
  if (!present()) return;
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (read_.count(k)) continue;
    std::string best;
    size_t best_d = 3;  // suggest only close names
    for (const auto& r : read_) {
      const size_t d = edit_distance(k, r);
      if (d < best_d) {
        best_d = d;
        best = r;
      }
    }
    throw ConfigError("config: unknown key '" + key_path(k) + "'" + mark_text(kv.first.Mark()) +
                      (best.empty() ? "" : " (did you mean '" + best + "'?)"));
  }
}

const std::vector<std::string>& Document::known_sections() {
  static const std::vector<std::string> names{"registration", "register", "prior",  "mapping", "store",
                                              "path_following", "teach", "repeat", "sim"};
  return names;
}

namespace {
void check_top_level(const YAML::Node& root, const std::string& origin) {
  if (absent(root)) return;
  if (!root.IsMap()) throw ConfigError(origin + ": the configuration must be a mapping of sections");
  for (const auto& kv : root) {
    const std::string k = kv.first.as<std::string>();
    const auto& known = Document::known_sections();
    if (std::find(known.begin(), known.end(), k) != known.end()) continue;
    std::string best;
    size_t best_d = 3;
    for (const auto& r : known)
      if (const size_t d = edit_distance(k, r); d < best_d) {
        best_d = d;
        best = r;
      }
    throw ConfigError(origin + ": unknown section '" + k + "'" + mark_text(kv.first.Mark()) +
                      (best.empty() ? "" : " (did you mean '" + best + "'?)"));
  }
}
}  // namespace

Document Document::load(const std::string& path) {
  Document d;
  d.origin_ = path.empty() ? "<built-in defaults>" : path;
  if (!path.empty()) d.root_ = load_file(path);
  check_top_level(d.root_, d.origin_);
  return d;
}

Document Document::from_string(const std::string& text, const std::string& origin) {
  Document d;
  d.origin_ = origin;
  d.root_ = load_string(text, origin);
  check_top_level(d.root_, d.origin_);
  return d;
}

Section Document::section(const std::string& name) const {
  const auto& known = known_sections();
  if (std::find(known.begin(), known.end(), name) == known.end())
    throw ConfigError("config: no section '" + name + "' is known");
  if (absent(root_)) return Section(YAML::Node(), name);
  const YAML::Node& r = root_;
  return Section(r[name], name);
}

}  // namespace wiln::config

#pragma once
// Strict reading of YAML configuration. Every module reads its own section through config::Section, which
// records the keys it asked for; Section::finish() then rejects any other key (a misspelt key is an error
// naming its full path, with a suggestion), so that no setting is silently ignored.
#include <yaml-cpp/yaml.h>

#include <optional>
#include <set>
#include <string>
#include <vector>

namespace wiln::config {

// Loads a YAML file; syntax errors become ConfigError with file, line and column.
YAML::Node load_file(const std::string& path);
YAML::Node load_string(const std::string& text, const std::string& origin = "<string>");

class Section {
 public:
  // `node` may be undefined or null (every value then takes its default). `path` is the dotted key path
  // used in messages ("registration.matcher").
  Section(YAML::Node node, std::string path);

  const std::string& path() const { return path_; }
  bool present() const { return node_.IsDefined() && !node_.IsNull(); }
  bool has(const std::string& key) const;

  double number(const std::string& key, double fallback, double min, double max);
  int integer(const std::string& key, int fallback, int min, int max);
  bool flag(const std::string& key, bool fallback);
  std::string text(const std::string& key, const std::string& fallback, const std::vector<std::string>& allowed = {});
  // A fixed-size list of numbers (size 0 = any size).
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback, size_t size = 0);
  // A nested mapping (absent → an empty section with every default).
  Section child(const std::string& key);
  // A sequence of mappings, one Section each (absent → empty).
  std::vector<Section> list(const std::string& key);
  // The raw node for a key that holds a list the caller interprets itself (marks it as read).
  YAML::Node raw(const std::string& key);

  // Throws ConfigError for the first key that nobody read.
  void finish() const;

 private:
  YAML::Node get(const std::string& key);
  std::string key_path(const std::string& key) const;
  YAML::Node node_;
  std::string path_;
  std::set<std::string> read_;
};

// A whole configuration file (config/wiln.yaml): top-level sections, one per module. Unknown top-level
// names are rejected at load; each module then reads (and checks) its own section.
class Document {
 public:
  // Top-level sections wiln knows.
  static const std::vector<std::string>& known_sections();
  // Empty path: built-in defaults (every section absent).
  static Document load(const std::string& path);
  static Document from_string(const std::string& text, const std::string& origin = "<string>");
  // Throws ConfigError for a name outside known_sections().
  Section section(const std::string& name) const;
  const std::string& origin() const { return origin_; }

 private:
  YAML::Node root_;
  std::string origin_;
};

}  // namespace wiln::config

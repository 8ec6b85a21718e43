#pragma once
// Minimal strict JSON and XML checkers for the analysis tests (no dependency for either in Debian's set).
#include <cctype>
#include <cstdlib>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace wiln::analysis::test {

// JSON (RFC 8259) value tree. parse_json throws std::runtime_error on anything malformed.
struct Json {
  enum Type { Null, Bool, Number, String, Array, Object } type = Null;
  bool b = false;
  double num = 0;
  std::string str;
  std::vector<Json> items;
  std::map<std::string, Json> fields;
  const Json& at(const std::string& k) const {
    const auto it = fields.find(k);
    if (it == fields.end()) throw std::runtime_error("no key " + k);
    return it->second;
  }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& s) : s_(s) {}
  Json parse() {
    Json v = value();
    ws();
    if (i_ != s_.size()) fail("trailing characters");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& w) { throw std::runtime_error("JSON: " + w + " at " + std::to_string(i_)); }
  void ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r')) ++i_;
  }
  bool lit(const char* w) {
    const std::string t(w);
    if (s_.compare(i_, t.size(), t) == 0) {
      i_ += t.size();
      return true;
    }
    return false;
  }
  std::string string() {
    if (s_[i_] != '"') fail("expected string");
    ++i_;
    std::string out;
    while (true) {
      if (i_ >= s_.size()) fail("unterminated string");
      const unsigned char c = static_cast<unsigned char>(s_[i_++]);
      if (c == '"') return out;
      if (c < 0x20) fail("raw control character in string");
      if (c != '\\') {
        out += static_cast<char>(c);
        continue;
      }
      const char e = s_[i_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'u': {
          const long cp = std::strtol(s_.substr(i_, 4).c_str(), nullptr, 16);
          if (cp >= 0x80) fail("test parser handles only ASCII \\u escapes");
          out += static_cast<char>(cp);
          i_ += 4;
          break;
        }
        default: fail("bad escape");
      }
    }
  }
  Json value() {
    ws();
    if (i_ >= s_.size()) fail("unexpected end");
    Json v;
    const char c = s_[i_];
    if (c == '{') {
      v.type = Json::Object;
      ++i_;
      ws();
      if (s_[i_] == '}') {
        ++i_;
        return v;
      }
      while (true) {
        ws();
        const std::string k = string();
        ws();
        if (s_[i_++] != ':') fail("expected :");
        if (v.fields.count(k)) fail("duplicate key " + k);
        v.fields[k] = value();
        ws();
        if (s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (s_[i_++] != '}') fail("expected }");
        return v;
      }
    }
    if (c == '[') {
      v.type = Json::Array;
      ++i_;
      ws();
      if (s_[i_] == ']') {
        ++i_;
        return v;
      }
      while (true) {
        v.items.push_back(value());
        ws();
        if (s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (s_[i_++] != ']') fail("expected ]");
        return v;
      }
    }
    if (c == '"') {
      v.type = Json::String;
      v.str = string();
      return v;
    }
    if (lit("true")) return v.type = Json::Bool, v.b = true, v;
    if (lit("false")) return v.type = Json::Bool, v;
    if (lit("null")) return v;
    // Number: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
    const std::size_t start = i_;
    if (s_[i_] == '-') ++i_;
    if (i_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[i_]))) fail("bad value");
    if (s_[i_] == '0') ++i_;
    else
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    if (i_ < s_.size() && s_[i_] == '.') {
      ++i_;
      if (!std::isdigit(static_cast<unsigned char>(s_[i_]))) fail("bad fraction");
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
      ++i_;
      if (s_[i_] == '+' || s_[i_] == '-') ++i_;
      if (!std::isdigit(static_cast<unsigned char>(s_[i_]))) fail("bad exponent");
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    v.type = Json::Number;
    v.num = std::strtod(s_.substr(start, i_ - start).c_str(), nullptr);
    return v;
  }
  const std::string& s_;
  std::size_t i_ = 0;
};

inline Json parse_json(const std::string& s) { return JsonParser(s).parse(); }

// XML well-formedness, minimally: every start tag closed by the matching end tag in order, attribute quotes
// balanced, no raw '<' or stray '&' in text. Returns the element names in document order.
inline std::vector<std::string> check_xml(const std::string& s) {
  std::vector<std::string> stack, names;
  std::size_t i = 0;
  auto text_ok = [&](std::size_t a, std::size_t b) {
    for (std::size_t k = a; k < b; ++k)
      if (s[k] == '&') {
        const std::size_t semi = s.find(';', k);
        const std::string ent = s.substr(k, semi - k + 1);
        if (ent != "&amp;" && ent != "&lt;" && ent != "&gt;" && ent != "&quot;" && ent != "&apos;")
          throw std::runtime_error("XML: bad entity " + ent);
      }
  };
  while (true) {
    const std::size_t lt = s.find('<', i);
    text_ok(i, lt == std::string::npos ? s.size() : lt);
    if (lt == std::string::npos) break;
    if (s.compare(lt, 5, "<?xml") == 0) {
      i = s.find("?>", lt) + 2;
      continue;
    }
    // The tag ends at the first '>' outside quotes.
    std::size_t k = lt + 1;
    bool quoted = false;
    while (k < s.size() && (quoted || s[k] != '>')) {
      if (s[k] == '"') quoted = !quoted;
      if (!quoted && s[k] == '<') throw std::runtime_error("XML: '<' inside a tag");
      ++k;
    }
    if (k >= s.size()) throw std::runtime_error("XML: unterminated tag");
    const std::string tag = s.substr(lt + 1, k - lt - 1);
    i = k + 1;
    if (tag.empty()) throw std::runtime_error("XML: empty tag");
    if (tag[0] == '/') {
      const std::string name = tag.substr(1);
      if (stack.empty() || stack.back() != name) throw std::runtime_error("XML: </" + name + "> does not close <" + (stack.empty() ? "" : stack.back()) + ">");
      stack.pop_back();
      continue;
    }
    const bool self = tag.back() == '/';
    const std::string name = tag.substr(0, tag.find_first_of(" \n\t/"));
    text_ok(lt, k);  // attribute values may hold entities only
    names.push_back(name);
    if (!self) stack.push_back(name);
  }
  if (!stack.empty()) throw std::runtime_error("XML: <" + stack.back() + "> not closed");
  return names;
}

}  // namespace wiln::analysis::test

#include "wiln/core/io/tum.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "wiln/core/error.hpp"

namespace wiln::io {

std::vector<StampedTransform> parse_tum(const std::string& text, const std::string& name) {
  std::vector<StampedTransform> out;
  std::istringstream in(text);
  std::string line;
  std::uint64_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    double v[8];
    const char* p = line.c_str() + first;
    int k = 0;
    for (; k < 8; ++k) {
      while (*p == ' ' || *p == '\t' || *p == ',') ++p;
      if (*p == '\0' || *p == '\r') break;
      char* end = nullptr;
      errno = 0;
      v[k] = std::strtod(p, &end);
      if (end == p || errno == ERANGE) throw FileError::at_line(name, n, "not a number: '" + std::string(p).substr(0, 20) + "'");
      if (!std::isfinite(v[k])) throw FileError::at_line(name, n, "non-finite value");
      p = end;
    }
    while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
    if (k < 8 || *p != '\0')
      throw FileError::at_line(name, n, "expected 8 values 't x y z qx qy qz qw'" +
                                            std::string(k < 8 ? ", got " + std::to_string(k) : ", got more"));
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3)
      throw FileError::at_line(name, n, "quaternion norm " + std::to_string(q.norm()) + " is not 1");
    q.normalize();
    if (!out.empty() && v[0] <= out.back().t)
      throw FileError::at_line(name, n, "time " + std::to_string(v[0]) + " is not after the previous one");
    StampedTransform s;
    s.t = v[0];
    s.pose.linear() = q.toRotationMatrix();
    s.pose.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    out.push_back(s);
  }
  if (out.empty()) throw FileError::whole(name, "no poses");
  return out;
}

std::vector<StampedTransform> read_tum(const std::filesystem::path& file) {
  std::ifstream f(file, std::ios::binary);
  if (!f) throw FileError::whole(file.string(), "cannot open");
  std::ostringstream ss;
  ss << f.rdbuf();
  return parse_tum(ss.str(), file.string());
}

}  // namespace wiln::io

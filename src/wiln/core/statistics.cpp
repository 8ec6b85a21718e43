#include "wiln/core/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "wiln/core/error.hpp"

namespace wiln::stats {

namespace {
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

std::vector<double> valid(std::span<const double> v) {
  std::vector<double> out;
  out.reserve(v.size());
  for (double x : v)
    if (!std::isnan(x)) out.push_back(x);
  return out;
}

double empty_result(OnEmpty on_empty, std::string_view op, std::string_view what) {
  if (on_empty == OnEmpty::Throw)
    throw Error(std::string(op) + " of " + std::string(what) + ": no value (empty, or every entry is NaN)");
  return kNan;
}
}  // namespace

std::size_t count(std::span<const double> values) {
  return static_cast<std::size_t>(std::count_if(values.begin(), values.end(), [](double x) { return !std::isnan(x); }));
}

double mean(std::span<const double> values, OnEmpty on_empty, std::string_view what) {
  double sum = 0;
  std::size_t n = 0;
  for (double x : values)
    if (!std::isnan(x)) {
      sum += x;
      ++n;
    }
  return n == 0 ? empty_result(on_empty, "mean", what) : sum / static_cast<double>(n);
}

double min(std::span<const double> values, OnEmpty on_empty, std::string_view what) {
  double m = kNan;
  for (double x : values)
    if (!std::isnan(x) && (std::isnan(m) || x < m)) m = x;
  return std::isnan(m) ? empty_result(on_empty, "min", what) : m;
}

double max(std::span<const double> values, OnEmpty on_empty, std::string_view what) {
  double m = kNan;
  for (double x : values)
    if (!std::isnan(x) && (std::isnan(m) || x > m)) m = x;
  return std::isnan(m) ? empty_result(on_empty, "max", what) : m;
}

double percentile(std::span<const double> values, double p, OnEmpty on_empty, std::string_view what) {
  if (!(p >= 0 && p <= 100)) throw Error("percentile of " + std::string(what) + ": p = " + std::to_string(p) + " is not in [0, 100]");
  std::vector<double> v = valid(values);
  if (v.empty()) return empty_result(on_empty, "percentile", what);
  // Rank h = p/100 · (n − 1); interpolate between the order statistics floor(h) and floor(h) + 1.
  const double h = p / 100.0 * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(lo), v.end());
  const double a = v[lo];
  if (lo + 1 >= v.size() || h == static_cast<double>(lo)) return a;
  const double b = *std::min_element(v.begin() + static_cast<std::ptrdiff_t>(lo) + 1, v.end());
  if (a == b) return a;  // also keeps inf − inf from producing NaN
  return a + (h - static_cast<double>(lo)) * (b - a);
}

double median(std::span<const double> values, OnEmpty on_empty, std::string_view what) {
  const double m = percentile(values, 50.0, OnEmpty::Nan, what);
  return std::isnan(m) ? empty_result(on_empty, "median", what) : m;
}

}  // namespace wiln::stats

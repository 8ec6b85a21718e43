#include "wiln/prior/point_times.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "wiln/core/error.hpp"

namespace wiln::prior {

const char* to_string(TimeUnit u) {
  switch (u) {
    case TimeUnit::Auto: return "auto";
    case TimeUnit::Seconds: return "seconds";
    case TimeUnit::Nanoseconds: return "nanoseconds";
    case TimeUnit::Absolute: return "absolute";
  }
  return "?";
}

TimeUnit time_unit_from_string(const std::string& s) {
  if (s == "auto") return TimeUnit::Auto;
  if (s == "seconds") return TimeUnit::Seconds;
  if (s == "nanoseconds") return TimeUnit::Nanoseconds;
  if (s == "absolute") return TimeUnit::Absolute;
  throw Error("unknown per-point time unit '" + s + "' (auto, seconds, nanoseconds, absolute)");
}

std::optional<PointTimes> detect_point_times(const PointCloud& cloud, const PointTimeOptions& o) {
  const Descriptor* d = nullptr;
  for (const auto& name : o.fields)
    if ((d = cloud.find(name)) != nullptr) break;
  if (!d) return std::nullopt;
  if (d->dim() != 1) throw Error("per-point time field '" + d->name + "' has " + std::to_string(d->dim()) + " rows, not 1");

  const auto& v = d->data;
  const Eigen::Index n = v.cols();
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  bool integral = true;
  for (Eigen::Index i = 0; i < n; ++i) {
    const float x = v(0, i);
    if (!std::isfinite(x))
      throw Error("per-point time field '" + d->name + "' holds a non-finite value at point " + std::to_string(i));
    lo = std::min(lo, x);
    hi = std::max(hi, x);
    integral = integral && x == std::nearbyint(x);
  }
  PointTimes out;
  out.field = d->name;
  if (n == 0) return out;

  const double mag = std::max(std::abs(double(lo)), std::abs(double(hi)));
  const double stamp = cloud.stamp;
  TimeUnit unit = o.unit;
  if (unit == TimeUnit::Auto) {
    // Relative seconds first: offsets within one sweep of the stamp. Then absolute seconds near a known
    // stamp (tested before nanoseconds: a float near 1.7e9 s is a whole number too). Then integer
    // nanoseconds (whole numbers up to ~1e9).
    const double ulp = double(std::nextafter(static_cast<float>(mag), std::numeric_limits<float>::infinity())) - double(float(mag));
    const double near = 2 * o.max_sweep + ulp;
    if (mag <= 2 * o.max_sweep)
      unit = TimeUnit::Seconds;
    else if (stamp > 2 * o.max_sweep && lo >= stamp - near && hi <= stamp + near)
      unit = TimeUnit::Absolute;
    else if (integral && mag * 1e-9 <= 2 * o.max_sweep)
      unit = TimeUnit::Nanoseconds;
    else {
      char buf[320];
      std::snprintf(buf, sizeof buf,
                    "per-point time field '%s': values in [%.9g, %.9g] fit neither seconds nor integer nanoseconds "
                    "relative to the scan stamp (%.6f s), nor absolute seconds near it; set prior.deskew.time_unit",
                    d->name.c_str(), double(lo), double(hi), stamp);
      throw Error(buf);
    }
  }
  double scale = 1.0, offset = 0.0;
  if (unit == TimeUnit::Nanoseconds) scale = 1e-9;
  if (unit == TimeUnit::Absolute) {
    // A float stamp near 1.7e9 s has a resolution of 128 s: such a field cannot be used (the reader must
    // store offsets, or pass double times to deskew()).
    const double ulp = double(std::nextafter(static_cast<float>(mag), std::numeric_limits<float>::infinity())) - double(float(mag));
    if (ulp > 1e-4) {
      char buf[256];
      std::snprintf(buf, sizeof buf,
                    "per-point time field '%s' holds absolute stamps (~%.6g s) as 32-bit floats, whose resolution "
                    "there is %.3g s: store offsets from the scan stamp instead",
                    d->name.c_str(), mag, ulp);
      throw Error(buf);
    }
    offset = -stamp;
  }
  out.unit = unit;
  out.offsets.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) out.offsets[static_cast<std::size_t>(i)] = double(v(0, i)) * scale + offset;
  out.min = double(lo) * scale + offset;
  out.max = double(hi) * scale + offset;
  if (out.max - out.min > o.max_sweep + 1e-6) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "per-point time field '%s' (%s) spans %.6f s, more than max_sweep (%.3f s)",
                  d->name.c_str(), to_string(unit), out.max - out.min, o.max_sweep);
    throw Error(buf);
  }
  return out;
}

}  // namespace wiln::prior

#pragma once
// Order statistics and means of a sample, as the report's evaluation uses them (§5.1, §5.4: median and maximum
// cross-track error, 90th percentiles; Table 2). NaN entries are skipped (a sweep without ground truth has a NaN
// localization error); ±inf are values. An empty sample (or one that is all NaN) gives NaN, or throws
// wiln::Error naming `what` when asked with OnEmpty::Throw.
#include <cstddef>
#include <span>
#include <string_view>

namespace wiln::stats {

enum class OnEmpty { Nan, Throw };

// Number of non-NaN entries.
std::size_t count(std::span<const double> values);
double mean(std::span<const double> values, OnEmpty on_empty = OnEmpty::Nan, std::string_view what = "sample");
double min(std::span<const double> values, OnEmpty on_empty = OnEmpty::Nan, std::string_view what = "sample");
double max(std::span<const double> values, OnEmpty on_empty = OnEmpty::Nan, std::string_view what = "sample");
double median(std::span<const double> values, OnEmpty on_empty = OnEmpty::Nan, std::string_view what = "sample");
// p in [0, 100]; linear interpolation between the closest ranks (NumPy's default, Hyndman & Fan type 7), so
// percentile(v, 50) == median(v). p outside [0, 100] or NaN throws wiln::Error.
double percentile(std::span<const double> values, double p, OnEmpty on_empty = OnEmpty::Nan,
                  std::string_view what = "sample");

}  // namespace wiln::stats

#pragma once
// TUM trajectory files ("t x y z qx qy qz qw" per line, '#' comments): the format of `wiln prior`, the
// simulator's ground truth and most SLAM evaluation tools (evo, rpg_trajectory_evaluation).
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "wiln/core/transform.hpp"

namespace wiln::io {

struct StampedTransform {
  double t = 0;
  Isometry3 pose = Isometry3::Identity();
};

// Throws wiln::FileError naming the line for a wrong field count, a non-number, NaN/inf, a quaternion far from
// unit norm (|‖q‖ − 1| > 1e-3; closer ones are normalized: files print 9 digits), or a time not after the
// previous one. An empty file is an error.
std::vector<StampedTransform> read_tum(const std::filesystem::path& file);
std::vector<StampedTransform> parse_tum(const std::string& text, const std::string& name);

}  // namespace wiln::io

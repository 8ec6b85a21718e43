#pragma once
// Synthetic structured scenes for registration tests: points sampled on known surfaces, so that two
// independent samplings of one scene share no exact point (as two real scans do not).
#include <random>

#include "wiln/core/point_cloud.hpp"

namespace wiln::test {

// A courtyard: ground plane, four walls at different angles and distances, boxes and vertical cylinders
// (trunks); ~n points, all within ~25 m of the origin.
PointCloud courtyard(std::mt19937_64& rng, int n, float noise_sigma = 0.0f);
// Points on the plane z = 0 within [-size, size]².
PointCloud plane(std::mt19937_64& rng, int n, float size);

}  // namespace wiln::test

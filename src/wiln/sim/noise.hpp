#pragma once
// Smooth 2-D value noise (bicubic-smoothstep interpolation of hashed lattice values) and its fractal sum.
// Used for terrain relief, snow-depth variation and forest density: cheap, seedable, order-independent.
#include <cstdint>

namespace wiln::sim {

// Value noise in [-1, 1] with lattice spacing `scale` metres.
double value_noise(std::uint64_t seed, double x, double y, double scale);
// Sum of `octaves` layers (each half the scale and amplitude of the previous), normalised to about [-1, 1].
double fractal_noise(std::uint64_t seed, double x, double y, double scale, int octaves);

}  // namespace wiln::sim

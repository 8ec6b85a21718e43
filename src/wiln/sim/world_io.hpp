#pragma once
// A world on disk (`wiln sim world --out DIR`): the world is regenerated from its seed and configuration,
// so DIR holds the recipe (world.yaml, with the hash that proves the regeneration identical) plus
// descriptions for people and other tools (paths.csv, trees.csv, buildings.csv, world.svg, world.png).
// Format "wiln-sim-world", version 1: docs/sim.md.
#include <cstdint>
#include <filesystem>
#include <string>

#include "wiln/sim/world.hpp"

namespace wiln::sim {

inline constexpr int kWorldFormatVersion = 1;

void save_world(const World& w, const std::filesystem::path& dir);
// Reads DIR/world.yaml, regenerates the world and checks its hash. Throws wiln::FileError on a missing or
// malformed file, wiln::Error when the regenerated world differs (another simulator version).
World load_world(const std::filesystem::path& dir);

// Top view: terrain shading, trees, paths with their widths, buildings, river, places; optionally a driven
// trajectory (x, y pairs) on top.
std::string world_svg(const World& w, const std::vector<Eigen::Vector2d>& trajectory = {});

// The same top view as a raster (world.png): `metres_per_pixel` per pixel, north up; places as white squares
// (no labels: the SVG has them). RGB, rows top (north) to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};
Image world_image(const World& w, double metres_per_pixel = 1.0, const std::vector<Eigen::Vector2d>& trajectory = {});

std::string hex64(std::uint64_t v);

}  // namespace wiln::sim

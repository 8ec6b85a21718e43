#pragma once
// A minimal PNG writer (8-bit RGB, no interlace, filter 0, zlib deflate; CRC-32 from zlib) for the world's
// top view (issue 5: "a top-view PNG or SVG"). Nothing else in wiln writes PNG, so it lives here.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace wiln::sim {

// `rgb` holds width·height·3 bytes, rows top to bottom. Throws wiln::FileError when the file cannot be written.
void write_png(const std::filesystem::path& file, int width, int height, const std::vector<std::uint8_t>& rgb);
// The same bytes, in memory.
std::string encode_png(int width, int height, const std::vector<std::uint8_t>& rgb);

}  // namespace wiln::sim

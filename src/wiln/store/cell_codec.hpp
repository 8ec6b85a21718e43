#pragma once
// The cell blob: one map cell (a PointCloud with every descriptor) as bytes, stored bit-exact, compressed and
// checksummed (issue 4; layout in docs/store.md). Every multi-byte field is little-endian.
//
//   header, 40 bytes, not compressed:
//     0  4  magic "WLNC"
//     4  2  u16 blob version (kCellBlobVersion)
//     6  2  u16 flags: bit 0 = float arrays byte-shuffled (below); other bits must be 0
//     8  4  u32 point count N
//    12  4  u32 descriptor count D
//    16  8  u64 payload bytes (uncompressed)
//    24  8  u64 compressed bytes (= blob size − 40)
//    32  4  u32 reserved, 0
//    36  4  u32 CRC-32 (zlib polynomial) of header bytes 0–35 followed by the uncompressed payload
//   payload, zlib stream (RFC 1950):
//     positions: 3×N float32
//     D times: u16 name length L, L bytes of name, u16 dim, u8 flags (bit 0 = is_direction), u8 0,
//              dim×N float32
//
// A float array of r×N values (column-major in memory, as Eigen keeps it) is stored either as is (r floats per
// point) or, with flag bit 0, byte-shuffled: for each row, for each byte 0..3 of the float, the N bytes of
// that row and byte. Shuffling puts the sign/exponent bytes of one coordinate together, which deflate
// compresses well (the low mantissa bytes of lidar points are noise and do not compress either way).
// The CRC covers the header too, so a flipped flag or count cannot decode into a different cloud.
#include <cstdint>
#include <span>
#include <vector>

#include "wiln/core/point_cloud.hpp"

namespace wiln::store {

inline constexpr std::uint16_t kCellBlobVersion = 1;
inline constexpr std::size_t kCellHeaderBytes = 40;

struct CellCodecOptions {
  // zlib 0 (store) … 9. 1: on real lidar cells level 6 is 2.2× slower for a 1.6 % smaller blob
  // (bench/bench_store.cpp, docs/store.md).
  int compression_level = 1;
  bool shuffle = true;        // byte-shuffle float arrays before deflate
};

struct CellBlobHeader {
  std::uint16_t version = 0, flags = 0;
  std::uint32_t points = 0, descriptors = 0;
  std::uint64_t payload_bytes = 0, compressed_bytes = 0;
  std::uint32_t crc = 0;
};

// Throws wiln::Error when the cloud cannot be stored: more than 2^32−1 points, an empty or over-long
// descriptor name, a descriptor whose column count differs from the point count.
std::vector<std::uint8_t> encode_cell(const PointCloud& cell, const CellCodecOptions& options = {});

// Checks the header (magic, version, flags, sizes) without decompressing. Throws wiln::Error naming the
// problem ("truncated blob", "bad magic", …); the caller adds the map / cell / file.
CellBlobHeader read_cell_header(std::span<const std::uint8_t> blob);

// Decodes and verifies everything: header, zlib stream, exact sizes, CRC, descriptor records, no trailing
// bytes. Throws wiln::Error naming the problem. stamp and frame of the result are left at their defaults.
PointCloud decode_cell(std::span<const std::uint8_t> blob);

// True when both clouds hold the same points and descriptors (names, order, dims, flags) bit for bit
// (NaN payloads and −0 included). stamp and frame are not compared.
bool bitwise_equal(const PointCloud& a, const PointCloud& b);

// zlib's CRC-32, continuing from `crc` (0 to start).
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

}  // namespace wiln::store

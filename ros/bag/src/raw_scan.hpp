#pragma once
// A structural check of a ROS bag v2.0 file, independent of rosbag_storage, which trusts the file: a garbage
// length or offset in an index record or inside a chunk makes it read out of bounds (a segfault, measured on
// a real bag with 64 bytes overwritten). scan_bag() checks every top-level record (framing, the bag header,
// connection, chunk-info and index-data records, and that every index entry points inside its chunk) reading
// all but the chunk payloads; verify_chunks() decompresses every chunk and checks that each indexed message
// record lies inside it. Both throw wiln::FileError naming the file and, when known, the byte offset.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace wiln::bag::detail {

struct RawChunk {
  std::uint64_t pos = 0;        // of the chunk record
  std::uint64_t data_pos = 0;   // of its (compressed) payload
  std::uint32_t data_len = 0;   // compressed bytes
  std::uint32_t size = 0;       // uncompressed bytes
  std::string compression;      // none | bz2 | lz4
  std::vector<std::uint32_t> offsets;  // of the indexed records inside the uncompressed chunk
};

struct RawScan {
  std::uint64_t size = 0;
  std::uint64_t index_pos = 0;
  std::uint32_t chunk_count = 0, conn_count = 0;  // from the bag header record
  std::map<std::string, std::int64_t> chunks;    // compression → count
  std::vector<RawChunk> chunk_list;
};

RawScan scan_bag(const std::filesystem::path& path);
void verify_chunks(const std::filesystem::path& path, const RawScan& scan);

}  // namespace wiln::bag::detail

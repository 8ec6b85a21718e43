#pragma once
// Point-cloud readers and writers: PLY (ascii, binary little/big endian, any scalar property type), PCD
// (ascii, binary, binary_compressed), legacy ASCII VTK POLYDATA with SCALARS (libpointmatcher's format),
// CSV (with or without header), KITTI velodyne .bin. Writers: binary PLY and binary PCD.
//
// Every reader either returns the whole cloud or throws wiln::FileError naming the file, the line (text) or
// byte offset (binary) and the problem: never a crash, never a silently short cloud.
//
// Invalid returns (NaN, inf, exact (0,0,0) "no return" points) are dropped by default and counted in
// ReadStats; ReadOptions::keep_invalid keeps them.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "wiln/core/point_cloud.hpp"

namespace wiln::io {

enum class Format { Auto, Ply, Pcd, Vtk, Csv, KittiBin };

struct ReadOptions {
  bool keep_invalid = false;  // keep NaN / inf / (0,0,0) points
  Format format = Format::Auto;  // Auto: from the file extension
};

struct ReadStats {
  std::int64_t points_in_file = 0;
  std::int64_t dropped_non_finite = 0;
  std::int64_t dropped_zero = 0;
  std::int64_t dropped() const { return dropped_non_finite + dropped_zero; }
};

// Format from the extension (.ply .pcd .vtk .csv .txt .bin); throws FileError for an unknown extension.
Format format_of(const std::filesystem::path& path);

PointCloud read_cloud(const std::filesystem::path& path, const ReadOptions& options = {}, ReadStats* stats = nullptr);
// Parses a file already in memory (`name` is used in messages). The entry point the fuzzers drive.
PointCloud read_cloud_buffer(std::string_view data, Format format, const std::string& name,
                             const ReadOptions& options = {}, ReadStats* stats = nullptr);

// Writes binary little-endian PLY or binary PCD, chosen by extension (.ply / .pcd), atomically (a temporary
// file in the same folder, then rename). Positions and every descriptor are written.
void write_cloud(const std::filesystem::path& path, const PointCloud& cloud);

// Atomically replaces `path` with `text` (temporary file in the same folder, fsync, rename): a reader never sees
// a half-written file and a crash leaves the old one. Throws wiln::FileError.
void write_text_atomic(const std::filesystem::path& path, std::string_view text);

// The last step of every atomic write: fsyncs the finished temporary file `tmp`, renames it onto `path` (same
// folder), then fsyncs the folder, so that after a power loss the folder holds the new file and not the old one or
// none (rename alone is atomic but not durable). On failure `tmp` is removed and wiln::FileError names `path`.
void commit_file(const std::filesystem::path& tmp, const std::filesystem::path& path);

}  // namespace wiln::io

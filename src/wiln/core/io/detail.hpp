#pragma once
// Private helpers shared by the readers and writers (not installed, not part of the API): bounds-checked text
// and byte cursors, number parsing, scalar loading with either endianness, and CloudBuilder, which maps a
// file's field names onto PointCloud positions and descriptors the same way for every format.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/core/point_cloud.hpp"

namespace wiln::io::detail {

// ---- per-format entry points (data is the whole file) ----
PointCloud read_ply(std::string_view data, const std::string& name, const ReadOptions& opt, ReadStats* stats);
PointCloud read_pcd(std::string_view data, const std::string& name, const ReadOptions& opt, ReadStats* stats);
PointCloud read_vtk(std::string_view data, const std::string& name, const ReadOptions& opt, ReadStats* stats);
PointCloud read_csv(std::string_view data, const std::string& name, const ReadOptions& opt, ReadStats* stats);
PointCloud read_kitti(std::string_view data, const std::string& name, const ReadOptions& opt, ReadStats* stats);
std::string write_ply(const PointCloud& cloud);  // the file's bytes
std::string write_pcd(const PointCloud& cloud);

// ---- numbers ----
// Whole-token parses (no trailing characters). Accept a leading '+', "nan", "inf" (from_chars does not take '+').
bool parse_double(std::string_view tok, double& out);
bool parse_u64(std::string_view tok, std::uint64_t& out);
// double → float without the undefined behaviour of an out-of-range conversion (saturates to ±inf).
float to_float(double v);
// Lower-case ASCII copy (field names are compared case-insensitively).
std::string lower(std::string_view s);
inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }
std::string_view trim(std::string_view s);
// Splits on runs of blanks (space, tab, \r) into `out` (cleared first).
void split_ws(std::string_view line, std::vector<std::string_view>& out);
// Printable excerpt of a token for messages (truncated, control bytes escaped).
std::string quote(std::string_view tok);

// ---- text cursor ----
// Walks a buffer line by line or token by token, keeping the 1-based line number for messages.
class TextCursor {
 public:
  TextCursor(std::string_view data, const std::string& name) : data_(data), name_(&name) {}
  // Next line without its terminator ("\n" or "\r\n"); false at the end of the buffer.
  bool next_line(std::string_view& line);
  // Next whitespace-separated token, crossing newlines; false at the end.
  bool next_token(std::string_view& tok);
  // Next token that must exist: `what` names it in the error.
  std::string_view need_token(const char* what);
  double need_double(const char* what);
  std::uint64_t need_u64(const char* what);
  // Skips blanks and newlines; true when only whitespace remains.
  bool only_space_left();
  std::uint64_t line() const { return last_line_; }
  std::size_t offset() const { return pos_; }
  std::size_t remaining() const { return data_.size() - pos_; }
  std::string_view rest() const { return data_.substr(pos_); }
  [[noreturn]] void fail(const std::string& what) const { throw FileError::at_line(*name_, last_line_, what); }
  [[noreturn]] void fail_at(std::uint64_t line, const std::string& what) const {
    throw FileError::at_line(*name_, line, what);
  }

 private:
  std::string_view data_;
  const std::string* name_;  // pointer, so that a cursor can be saved and restored (peeking)
  std::size_t pos_ = 0;
  std::uint64_t cur_line_ = 1;   // line of pos_
  std::uint64_t last_line_ = 1;  // line of the last line/token returned (what messages name)
};

// ---- binary ----
enum class Scalar : std::uint8_t { I8, U8, I16, U16, I32, U32, I64, U64, F32, F64 };
std::size_t size_of(Scalar t);
bool is_integer(Scalar t);
// Reads one scalar at p (which must hold size_of(t) bytes), converting from the file's byte order.
inline double load_scalar(const unsigned char* p, Scalar t, bool big_endian) {
  unsigned char b[8];
  const std::size_t n = size_of(t);
  std::memcpy(b, p, n);
  if (big_endian != (std::endian::native == std::endian::big))
    for (std::size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
  switch (t) {
    case Scalar::I8: { std::int8_t v; std::memcpy(&v, b, 1); return v; }
    case Scalar::U8: { std::uint8_t v; std::memcpy(&v, b, 1); return v; }
    case Scalar::I16: { std::int16_t v; std::memcpy(&v, b, 2); return v; }
    case Scalar::U16: { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
    case Scalar::I32: { std::int32_t v; std::memcpy(&v, b, 4); return v; }
    case Scalar::U32: { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
    case Scalar::I64: { std::int64_t v; std::memcpy(&v, b, 8); return static_cast<double>(v); }
    case Scalar::U64: { std::uint64_t v; std::memcpy(&v, b, 8); return static_cast<double>(v); }
    case Scalar::F32: { float v; std::memcpy(&v, b, 4); return v; }
    case Scalar::F64: { double v; std::memcpy(&v, b, 8); return v; }
  }
  return 0.0;
}

// Appends little-endian bytes of trivially copyable values (writers).
template <class T>
void put_le(std::string& out, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

// Header + one little-endian float record per point (xyz, then every descriptor's rows in order): the
// body layout binary PLY and binary PCD share.
std::string binary_float_records(const std::string& header, const PointCloud& cloud);

// Rejects a point count that the remaining bytes cannot hold (each point needs at least `min_bytes_per_point`),
// before anything is allocated: a 100-byte file cannot promise 10^12 points.
void check_count(const std::string& name, std::uint64_t count, std::uint64_t min_bytes_per_point,
                 std::uint64_t available, std::uint64_t where, bool text, const char* what);

// ---- field mapping ----
enum class TimeUnit : std::uint8_t { Seconds, Nanoseconds };

// Collects a file's fields, maps their names onto the cloud (positions, "normals", "intensity", "time",
// name_0..name_k groups, other descriptors), then receives values by (slot, point).
//   x y z                                  → positions (required; a missing z is allowed only via allow_2d)
//   nx ny nz / normal_x normal_y normal_z   → "normals" (3, direction), only when all three are present
//   intensity, scalar_intensity, reflectance → "intensity" (the first one found; later ones keep their names)
//   time, t, timestamp                      → "time", seconds relative to PointCloud::stamp (see finish())
//   ring                                    → "ring"
//   name_0, name_1, .. name_{k-1} (k ≥ 2)   → one k-dim descriptor "name" (what the writers emit)
//   anything else                           → a descriptor of that name (dim = the field's component count)
class CloudBuilder {
 public:
  explicit CloudBuilder(const std::string& file) : file_(file) {}
  // Declares a field of `count` components, in file order. Returns its first slot (components follow).
  int add(std::string_view name, int count = 1, TimeUnit unit = TimeUnit::Seconds);
  // Declares a field stored under exactly `target` (no name mapping), e.g. VTK NORMALS of any name.
  int add_as(std::string_view target, int count, bool is_direction);
  // A field that is parsed and thrown away (PCD "_" padding, PLY list properties).
  int add_skip(int count = 1);
  int slots() const { return static_cast<int>(slot_decl_.size()); }
  // Resolves names and allocates n points. allow_2d: no z field means z = 0 (libpointmatcher's 2-D files).
  void allocate(PointCloud::Index n, bool allow_2d = false);
  PointCloud::Index size() const { return cloud_.size(); }
  inline void set(int slot, PointCloud::Index i, double v) {
    const Slot& s = slots_[static_cast<std::size_t>(slot)];
    if (s.f) s.f[i * s.stride] = to_float(v);
    else if (s.d) s.d[i] = v;
  }
  // Time conversion (absolute stamps become PointCloud::stamp + offsets), invalid-point policy, stats.
  PointCloud finish(const ReadOptions& opt, ReadStats* stats, double header_stamp = 0.0);

 private:
  struct Decl {
    std::string name;
    int count;
    TimeUnit unit;
    bool skip = false;
    bool explicit_target = false;
    bool is_direction = false;
  };
  struct Slot {
    float* f = nullptr;  // float destination, stride in floats
    PointCloud::Index stride = 0;
    double* d = nullptr;  // double destination (time keeps double precision until finish())
  };
  const std::string& file_;
  std::vector<Decl> decls_;
  std::vector<int> slot_decl_;  // slot → declaration index
  std::vector<Slot> slots_;
  PointCloud cloud_;
  std::vector<double> time_;
  TimeUnit time_unit_ = TimeUnit::Seconds;
  bool has_time_ = false;
};

// ---- writers ----
// Atomically replaces `path` with `bytes` (temporary file in the same folder, fsync, rename).
void write_file_atomic(const std::string& path, std::string_view bytes);
// Field names a writer emits for a descriptor: normals → nx/ny/nz (PLY) or normal_x.. (PCD), k-dim → name_i.
void check_writable_name(const std::string& name);
// Runs the readers' name mapping on the fields a writer is about to emit (name, component count) and checks
// that it gives back exactly the cloud's descriptors (names and dimensions). Names that would collide or
// merge on reading (a 1-D "hist_2" beside a 2-D "hist" flattened to hist_0 hist_1), or be renamed (a lone
// "reflectance" reads as "intensity"), make the write fail with wiln::Error before any byte is written.
void check_fields_read_back(const std::vector<std::pair<std::string, int>>& fields, const PointCloud& cloud);

}  // namespace wiln::io::detail

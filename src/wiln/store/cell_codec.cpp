#include "wiln/store/cell_codec.hpp"

#include <zlib.h>

#include <bit>
#include <cstring>
#include <limits>
#include <set>
#include <string>

#include "wiln/core/error.hpp"

namespace wiln::store {

namespace {

constexpr std::uint8_t kMagic[4] = {'W', 'L', 'N', 'C'};
constexpr std::uint16_t kFlagShuffled = 1;
constexpr std::uint16_t kKnownFlags = kFlagShuffled;
constexpr std::uint8_t kDescriptorDirection = 1;
constexpr std::size_t kMaxName = 1024;
constexpr int kMaxDim = 4096;
constexpr std::uint32_t kMaxDescriptors = 4096;
// deflate cannot expand more than ~1032:1 (RFC 1951 worst case), so a header claiming more is damaged;
// checked before allocating so that a corrupt size cannot ask for gigabytes.
constexpr std::uint64_t kMaxInflateRatio = 1040;
constexpr std::uint64_t kMaxPayload = std::uint64_t{1} << 32;
// Descriptor floats per point a cell may carry (a map cell has 9): the encoder refuses more, so that the decoder
// can bound the payload by the point count and a damaged header cannot make it allocate gigabytes before the
// checksum can tell.
constexpr std::uint64_t kMaxFloatsPerPoint = 64;

// The limits of a descriptor record, checked alike by the encoder (which refuses to write beyond them) and the
// decoder (which refuses to read beyond them), so that every cell that decodes encodes again (found by
// fuzz_cell: a 0-point cell with a 33 000-dimensional descriptor decoded and could not be stored again).
void check_descriptor(const std::string& name, int dim) {
  if (name.empty() || name.size() > kMaxName)
    throw Error("descriptor name '" + name + "' is empty or longer than " + std::to_string(kMaxName) + " bytes");
  if (dim < 1 || dim > kMaxDim) throw Error("descriptor '" + name + "' has dimension " + std::to_string(dim));
}

void check_floats_per_point(std::uint64_t floats) {
  if (floats > kMaxFloatsPerPoint)
    throw Error("cell has " + std::to_string(floats) + " descriptor values per point; at most " +
                std::to_string(kMaxFloatsPerPoint) + " are stored");
}

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int b = 0; b < 4; ++b) p[b] = static_cast<std::uint8_t>(v >> (8 * b));
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int b = 0; b < 8; ++b) p[b] = static_cast<std::uint8_t>(v >> (8 * b));
}
std::uint16_t get_u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int b = 3; b >= 0; --b) v = (v << 8) | p[b];
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int b = 7; b >= 0; --b) v = (v << 8) | p[b];
  return v;
}

// Writes rows×n floats (column-major) at out; returns bytes written (4·rows·n).
std::size_t put_floats(std::uint8_t* out, const float* data, Eigen::Index rows, Eigen::Index n, bool shuffle) {
  const auto count = static_cast<std::size_t>(rows * n);
  if (!shuffle) {
    if constexpr (std::endian::native == std::endian::little) {
      if (count) std::memcpy(out, data, count * 4);
    } else {
      for (std::size_t e = 0; e < count; ++e) put_u32(out + 4 * e, std::bit_cast<std::uint32_t>(data[e]));
    }
    return count * 4;
  }
  const auto N = static_cast<std::size_t>(n);
  for (Eigen::Index r = 0; r < rows; ++r) {
    std::uint8_t* plane = out + static_cast<std::size_t>(r) * 4 * N;
    for (std::size_t c = 0; c < N; ++c) {
      const auto u = std::bit_cast<std::uint32_t>(data[c * static_cast<std::size_t>(rows) + static_cast<std::size_t>(r)]);
      plane[c] = static_cast<std::uint8_t>(u);
      plane[N + c] = static_cast<std::uint8_t>(u >> 8);
      plane[2 * N + c] = static_cast<std::uint8_t>(u >> 16);
      plane[3 * N + c] = static_cast<std::uint8_t>(u >> 24);
    }
  }
  return count * 4;
}

void get_floats(float* data, const std::uint8_t* in, Eigen::Index rows, Eigen::Index n, bool shuffle) {
  const auto count = static_cast<std::size_t>(rows * n);
  if (!shuffle) {
    if constexpr (std::endian::native == std::endian::little) {
      if (count) std::memcpy(data, in, count * 4);
    } else {
      for (std::size_t e = 0; e < count; ++e) data[e] = std::bit_cast<float>(get_u32(in + 4 * e));
    }
    return;
  }
  const auto N = static_cast<std::size_t>(n);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const std::uint8_t* plane = in + static_cast<std::size_t>(r) * 4 * N;
    for (std::size_t c = 0; c < N; ++c) {
      const std::uint32_t u = std::uint32_t{plane[c]} | (std::uint32_t{plane[N + c]} << 8) |
                              (std::uint32_t{plane[2 * N + c]} << 16) | (std::uint32_t{plane[3 * N + c]} << 24);
      data[c * static_cast<std::size_t>(rows) + static_cast<std::size_t>(r)] = std::bit_cast<float>(u);
    }
  }
}

// The uncompressed payload lives in a per-thread buffer that is kept between cells: a fresh 1–2 MB buffer per
// cell costs more in page faults than the decoding itself (measured: 19 → see docs/store.md). A buffer grown
// past 64 MiB by an unusual cell is released after use.
std::vector<std::uint8_t>& payload_buffer(std::size_t bytes) {
  thread_local std::vector<std::uint8_t> buffer;
  if (buffer.size() < bytes) buffer.resize(bytes);
  return buffer;
}
void release_if_huge(std::vector<std::uint8_t>& buffer) {
  if (buffer.size() > (std::size_t{64} << 20)) std::vector<std::uint8_t>().swap(buffer);
}

std::uint32_t blob_crc(const std::uint8_t* header, std::span<const std::uint8_t> payload) {
  std::uint32_t c = crc32({header, 36});
  return crc32(payload, c);
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  uLong c = crc;
  const std::uint8_t* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {  // zlib takes uInt lengths
    const auto chunk = static_cast<uInt>(std::min<std::size_t>(left, 1u << 30));
    c = ::crc32(c, p, chunk);
    p += chunk;
    left -= chunk;
  }
  return static_cast<std::uint32_t>(c);
}

std::vector<std::uint8_t> encode_cell(const PointCloud& cell, const CellCodecOptions& options) {
  const Eigen::Index n = cell.size();
  if (n > static_cast<Eigen::Index>(std::numeric_limits<std::uint32_t>::max()))
    throw Error("cell has " + std::to_string(n) + " points; a cell blob holds at most 2^32-1");
  if (cell.descriptors().size() > kMaxDescriptors)
    throw Error("cell has " + std::to_string(cell.descriptors().size()) + " descriptors; at most " +
                std::to_string(kMaxDescriptors) + " are stored");
  if (options.compression_level < 0 || options.compression_level > 9)
    throw Error("cell compression level " + std::to_string(options.compression_level) + " is outside 0..9");
  std::uint64_t payload_bytes = 12 * static_cast<std::uint64_t>(n), floats_per_point = 0;
  for (const auto& d : cell.descriptors()) {
    check_descriptor(d.name, d.dim());
    if (d.data.cols() != n)
      throw Error("descriptor '" + d.name + "' has " + std::to_string(d.data.cols()) + " columns for " +
                  std::to_string(n) + " points");
    payload_bytes += 6 + d.name.size() + 4 * static_cast<std::uint64_t>(d.dim()) * static_cast<std::uint64_t>(n);
    floats_per_point += static_cast<std::uint64_t>(d.dim());
  }
  check_floats_per_point(floats_per_point);
  if (payload_bytes > kMaxPayload) throw Error("cell payload of " + std::to_string(payload_bytes) + " bytes is too large");

  std::vector<std::uint8_t>& buffer = payload_buffer(static_cast<std::size_t>(payload_bytes));
  const std::span<const std::uint8_t> payload(buffer.data(), static_cast<std::size_t>(payload_bytes));
  std::uint8_t* w = buffer.data();
  w += put_floats(w, cell.points().data(), 3, n, options.shuffle);
  for (const auto& d : cell.descriptors()) {
    put_u16(w, static_cast<std::uint16_t>(d.name.size()));
    std::memcpy(w + 2, d.name.data(), d.name.size());
    w += 2 + d.name.size();
    put_u16(w, static_cast<std::uint16_t>(d.dim()));
    w[2] = d.is_direction ? kDescriptorDirection : 0;
    w[3] = 0;
    w += 4;
    w += put_floats(w, d.data.data(), d.dim(), n, options.shuffle);
  }

  const uLong bound = compressBound(static_cast<uLong>(payload.size()));
  thread_local std::vector<std::uint8_t> zbuf;  // same reason as payload_buffer
  if (zbuf.size() < bound) zbuf.resize(bound);
  uLongf compressed = bound;
  const int zr = compress2(zbuf.data(), &compressed, payload.data(), static_cast<uLong>(payload.size()),
                           options.compression_level);
  if (zr != Z_OK) throw Error("cell compression failed (zlib error " + std::to_string(zr) + ")");
  std::vector<std::uint8_t> blob(kCellHeaderBytes + compressed);
  std::memcpy(blob.data() + kCellHeaderBytes, zbuf.data(), compressed);
  release_if_huge(zbuf);

  std::uint8_t* h = blob.data();
  std::memcpy(h, kMagic, 4);
  put_u16(h + 4, kCellBlobVersion);
  put_u16(h + 6, options.shuffle ? kFlagShuffled : 0);
  put_u32(h + 8, static_cast<std::uint32_t>(n));
  put_u32(h + 12, static_cast<std::uint32_t>(cell.descriptors().size()));
  put_u64(h + 16, payload_bytes);
  put_u64(h + 24, compressed);
  put_u32(h + 32, 0);
  put_u32(h + 36, blob_crc(h, payload));
  release_if_huge(buffer);
  return blob;
}

CellBlobHeader read_cell_header(std::span<const std::uint8_t> blob) {
  if (blob.size() < kCellHeaderBytes)
    throw Error("truncated blob (" + std::to_string(blob.size()) + " bytes, the header alone needs " +
                std::to_string(kCellHeaderBytes) + ")");
  const std::uint8_t* h = blob.data();
  if (std::memcmp(h, kMagic, 4) != 0) throw Error("not a wiln cell blob (bad magic)");
  CellBlobHeader hd;
  hd.version = get_u16(h + 4);
  hd.flags = get_u16(h + 6);
  hd.points = get_u32(h + 8);
  hd.descriptors = get_u32(h + 12);
  hd.payload_bytes = get_u64(h + 16);
  hd.compressed_bytes = get_u64(h + 24);
  hd.crc = get_u32(h + 36);
  if (hd.version == 0 || hd.version > kCellBlobVersion)
    throw Error("cell blob version " + std::to_string(hd.version) + " is not supported (this build reads version " +
                std::to_string(kCellBlobVersion) + ")");
  if ((hd.flags & ~kKnownFlags) != 0) throw Error("unknown cell blob flags " + std::to_string(hd.flags));
  if (get_u32(h + 32) != 0) throw Error("reserved header field is not zero");
  const std::uint64_t body = blob.size() - kCellHeaderBytes;
  if (hd.compressed_bytes > body)
    throw Error("truncated blob (header says " + std::to_string(hd.compressed_bytes) + " compressed bytes, " +
                std::to_string(body) + " present)");
  if (hd.compressed_bytes < body)
    throw Error(std::to_string(body - hd.compressed_bytes) + " trailing bytes after the compressed payload");
  if (hd.descriptors > kMaxDescriptors) throw Error("descriptor count " + std::to_string(hd.descriptors) + " is implausible");
  const std::uint64_t min_payload = 12ull * hd.points + 6ull * hd.descriptors;
  if (hd.payload_bytes < min_payload || hd.payload_bytes > kMaxPayload)
    throw Error("payload size " + std::to_string(hd.payload_bytes) + " does not fit " + std::to_string(hd.points) +
                " points and " + std::to_string(hd.descriptors) + " descriptors");
  const std::uint64_t max_payload =
      4ull * (3 + kMaxFloatsPerPoint) * hd.points + (6 + kMaxName) * static_cast<std::uint64_t>(hd.descriptors);
  if (hd.payload_bytes > max_payload)
    throw Error("payload size " + std::to_string(hd.payload_bytes) + " is implausible for " + std::to_string(hd.points) +
                " points and " + std::to_string(hd.descriptors) + " descriptors");
  if (hd.payload_bytes > hd.compressed_bytes * kMaxInflateRatio + 64)
    throw Error("payload size " + std::to_string(hd.payload_bytes) + " is impossible for " +
                std::to_string(hd.compressed_bytes) + " compressed bytes");
  return hd;
}

PointCloud decode_cell(std::span<const std::uint8_t> blob) {
  const CellBlobHeader hd = read_cell_header(blob);
  std::vector<std::uint8_t>& buffer = payload_buffer(static_cast<std::size_t>(hd.payload_bytes));
  struct Release {
    std::vector<std::uint8_t>& b;
    ~Release() { release_if_huge(b); }
  } release{buffer};
  const std::span<std::uint8_t> payload(buffer.data(), static_cast<std::size_t>(hd.payload_bytes));
  uLongf out_len = static_cast<uLongf>(payload.size());
  uLong in_len = static_cast<uLong>(hd.compressed_bytes);
  const int zr = uncompress2(payload.data(), &out_len, blob.data() + kCellHeaderBytes, &in_len);
  // uncompress2 reports a damaged or incomplete stream as Z_DATA_ERROR, a too-small output as Z_BUF_ERROR.
  if (zr == Z_DATA_ERROR) throw Error("compressed payload is corrupt or truncated (zlib stream error)");
  if (zr == Z_BUF_ERROR) throw Error("payload is larger than the header says");
  if (zr != Z_OK) throw Error("compressed payload cannot be read (zlib error " + std::to_string(zr) + ")");
  if (out_len != payload.size())
    throw Error("payload has " + std::to_string(out_len) + " bytes, the header says " + std::to_string(payload.size()));
  if (in_len != hd.compressed_bytes)
    throw Error(std::to_string(hd.compressed_bytes - in_len) + " bytes after the end of the compressed stream");
  if (blob_crc(blob.data(), payload) != hd.crc) throw Error("checksum mismatch");

  // The CRC matched, so what follows only fails for a blob written by a faulty encoder; still checked fully.
  const auto n = static_cast<Eigen::Index>(hd.points);
  const bool shuffle = (hd.flags & kFlagShuffled) != 0;
  const std::uint8_t* r = payload.data();
  const std::uint8_t* end = r + payload.size();
  auto need = [&](std::uint64_t bytes, const char* what) {
    if (static_cast<std::uint64_t>(end - r) < bytes) throw Error(std::string("payload ends inside ") + what);
  };
  PointCloud cloud(n);
  need(12ull * hd.points, "the positions");
  get_floats(cloud.points().data(), r, 3, n, shuffle);
  r += 12ull * hd.points;
  std::set<std::string> names;
  std::uint64_t floats_per_point = 0;
  for (std::uint32_t di = 0; di < hd.descriptors; ++di) {
    need(2, "a descriptor record");
    const std::size_t len = get_u16(r);
    r += 2;
    if (len == 0) throw Error("descriptor " + std::to_string(di) + " has an empty name");
    if (len > kMaxName) throw Error("descriptor " + std::to_string(di) + " has a name of " + std::to_string(len) + " bytes");
    need(len + 4, "a descriptor record");
    std::string name(reinterpret_cast<const char*>(r), len);
    r += len;
    const int dim = get_u16(r);
    const std::uint8_t flags = r[2];
    if (r[3] != 0 || (flags & ~kDescriptorDirection) != 0)
      throw Error("descriptor '" + name + "' has unknown flags");
    r += 4;
    check_descriptor(name, dim);
    check_floats_per_point(floats_per_point += static_cast<std::uint64_t>(dim));
    if (!names.insert(name).second) throw Error("descriptor '" + name + "' appears twice");
    const std::uint64_t bytes = 4ull * static_cast<std::uint64_t>(dim) * hd.points;
    need(bytes, "descriptor data");
    Eigen::MatrixXf& m = cloud.add_descriptor(name, dim, 0.0f, (flags & kDescriptorDirection) != 0);
    get_floats(m.data(), r, dim, n, shuffle);
    r += bytes;
  }
  if (r != end) throw Error(std::to_string(end - r) + " unexpected bytes after the last descriptor");
  return cloud;
}

bool bitwise_equal(const PointCloud& a, const PointCloud& b) {
  if (a.size() != b.size() || a.descriptors().size() != b.descriptors().size()) return false;
  const auto same = [](const float* x, const float* y, Eigen::Index count) {
    return count == 0 || std::memcmp(x, y, static_cast<std::size_t>(count) * sizeof(float)) == 0;
  };
  if (!same(a.points().data(), b.points().data(), a.points().size())) return false;
  for (std::size_t i = 0; i < a.descriptors().size(); ++i) {
    const Descriptor& da = a.descriptors()[i];
    const Descriptor& db = b.descriptors()[i];
    if (da.name != db.name || da.is_direction != db.is_direction || da.data.rows() != db.data.rows() ||
        da.data.cols() != db.data.cols() || !same(da.data.data(), db.data.data(), da.data.size()))
      return false;
  }
  return true;
}

}  // namespace wiln::store

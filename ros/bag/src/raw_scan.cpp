#include "raw_scan.hpp"

#include <bzlib.h>
#include <roslz4/lz4s.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <set>
#include <system_error>

#include "wiln/core/error.hpp"

namespace wiln::bag::detail {
namespace {

constexpr char kMagic[] = "#ROSBAG V2.0\n";
constexpr std::uint64_t kMagicLen = 13;
constexpr std::uint32_t kMaxHeader = 1u << 24;  // a record header is a few fields: 16 MiB is already absurd
enum : int { kMsgData = 0x02, kBagHeader = 0x03, kIndexData = 0x04, kChunk = 0x05, kChunkInfo = 0x06, kConnection = 0x07 };

std::uint32_t u32(const char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;  // bags are little-endian
}

struct Header {
  int op = -1;
  std::map<std::string, std::string> fields;
  const std::string* get(const char* k) const {
    auto it = fields.find(k);
    return it == fields.end() ? nullptr : &it->second;
  }
};

// Parses "u32 len, name=value" fields; `at` is the header's offset for messages. Empty string: fine.
std::string parse_header(const char* h, std::uint32_t hlen, Header& out) {
  for (std::uint32_t i = 0; i < hlen;) {
    if (hlen - i < 4) return "broken record header field";
    const std::uint32_t flen = u32(h + i);
    i += 4;
    if (flen > hlen - i) return "record header field longer than the header";
    const char* f = h + i;
    const char* eq = static_cast<const char*>(std::memchr(f, '=', flen));
    if (!eq) return "record header field without '='";
    std::string key(f, eq), val(eq + 1, f + flen);
    if (key == "op") {
      if (val.size() != 1) return "record op code of " + std::to_string(val.size()) + " bytes";
      out.op = static_cast<unsigned char>(val[0]);
    }
    out.fields[std::move(key)] = std::move(val);
    i += flen;
  }
  if (out.op < 0) return "record without an op code";
  return "";
}

bool field_u32(const Header& h, const char* k, std::uint32_t& v) {
  const std::string* s = h.get(k);
  if (!s || s->size() != 4) return false;
  v = u32(s->data());
  return true;
}
bool field_u64(const Header& h, const char* k, std::uint64_t& v) {
  const std::string* s = h.get(k);
  if (!s || s->size() != 8) return false;
  std::memcpy(&v, s->data(), 8);
  return true;
}

class File {
 public:
  explicit File(const std::filesystem::path& p) : name_(p.string()), in_(p, std::ios::binary) {
    if (!in_) throw FileError::whole(name_, "cannot open for reading");
  }
  void read(std::uint64_t pos, char* out, std::size_t n) {
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(pos));
    in_.read(out, static_cast<std::streamsize>(n));
    if (in_.gcount() != static_cast<std::streamsize>(n)) throw FileError::at_byte(name_, pos, "read error");
  }

 private:
  std::string name_;
  std::ifstream in_;
};

}  // namespace

RawScan scan_bag(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError::whole(name, "no such file");
  if (std::filesystem::is_directory(path, ec)) throw FileError::whole(name, "is a directory, not a bag file");
  RawScan scan;
  scan.size = std::filesystem::file_size(path, ec);
  if (ec) throw FileError::whole(name, "cannot read its size: " + ec.message());
  File in(path);
  char magic[kMagicLen] = {};
  const std::size_t got = static_cast<std::size_t>(std::min<std::uint64_t>(scan.size, kMagicLen));
  in.read(0, magic, got);
  if (got < kMagicLen || std::memcmp(magic, kMagic, kMagicLen) != 0) {
    if (got >= 9 && std::memcmp(magic, "#ROSBAG V", 9) == 0 && !(got >= 12 && std::memcmp(magic, kMagic, 12) == 0))
      throw FileError::whole(name, "unsupported bag version '" + std::string(magic, std::min<std::size_t>(got, 12)) +
                                       "' (wiln reads ROS 1 bag format 2.0)");
    if (got >= 12 && std::memcmp(magic, kMagic, 12) == 0) throw FileError::whole(name, "truncated bag: no bag header record");
    throw FileError::whole(name, "not a ROS 1 bag (no '#ROSBAG V2.0' magic line)");
  }
  std::uint64_t pos = kMagicLen;
  bool first = true;
  std::set<std::uint64_t> chunk_starts;
  std::set<std::uint32_t> connections, indexed_connections;
  std::uint32_t chunk_infos = 0;
  std::vector<char> header, data;
  while (pos < scan.size) {
    auto bad = [&](std::uint64_t at, const std::string& what) { return FileError::at_byte(name, at, what); };
    if (scan.size - pos < 4) throw bad(pos, "truncated bag: record cut short");
    char len4[4];
    in.read(pos, len4, 4);
    const std::uint32_t hlen = u32(len4);
    if (hlen > kMaxHeader) throw bad(pos, "corrupt bag: record header length " + std::to_string(hlen));
    if (scan.size - pos - 4 < static_cast<std::uint64_t>(hlen) + 4)
      throw bad(pos, "truncated bag: record header runs past the end of the file");
    header.resize(hlen);
    in.read(pos + 4, header.data(), hlen);
    in.read(pos + 4 + hlen, len4, 4);
    const std::uint32_t dlen = u32(len4);
    const std::uint64_t data_pos = pos + 8 + hlen;
    if (scan.size - data_pos < dlen)
      throw bad(pos, "truncated bag: record data (" + std::to_string(dlen) + " bytes) runs past the end of the file (" +
                         std::to_string(scan.size) + " bytes)");
    Header h;
    if (const std::string e = parse_header(header.data(), hlen, h); !e.empty()) throw bad(pos, "corrupt bag: " + e);
    if (first) {
      if (h.op != kBagHeader) throw bad(pos, "corrupt bag: first record is not the bag header");
      if (!field_u64(h, "index_pos", scan.index_pos) || !field_u32(h, "chunk_count", scan.chunk_count) ||
          !field_u32(h, "conn_count", scan.conn_count))
        throw bad(pos, "corrupt bag: bag header without index_pos, chunk_count or conn_count");
      if (scan.index_pos == 0)
        throw FileError::whole(name, "unindexed bag (the recording was interrupted?): run `rosbag reindex` on it");
      if (scan.index_pos > scan.size)
        throw FileError::whole(name, "truncated bag: its index should start at byte " + std::to_string(scan.index_pos) +
                                         " but the file has " + std::to_string(scan.size) + " bytes");
      first = false;
    } else if (h.op == kChunk) {
      RawChunk c;
      c.pos = pos;
      c.data_pos = data_pos;
      c.data_len = dlen;
      const std::string* comp = h.get("compression");
      if (!comp || !field_u32(h, "size", c.size)) throw bad(pos, "corrupt bag: chunk header without compression or size");
      c.compression = *comp;
      if (c.compression != "none" && c.compression != "bz2" && c.compression != "lz4")
        throw bad(pos, "corrupt bag: unknown chunk compression '" + c.compression + "'");
      if (c.compression == "none" && c.size != dlen)
        throw bad(pos, "corrupt bag: uncompressed chunk of " + std::to_string(dlen) + " bytes declares " +
                           std::to_string(c.size));
      ++scan.chunks[c.compression];
      chunk_starts.insert(pos);
      scan.chunk_list.push_back(std::move(c));
    } else if (h.op == kIndexData) {
      std::uint32_t ver = 0, conn = 0, count = 0;
      if (!field_u32(h, "ver", ver) || !field_u32(h, "conn", conn) || !field_u32(h, "count", count) || ver != 1)
        throw bad(pos, "corrupt bag: index record without ver=1, conn or count");
      if (scan.chunk_list.empty()) throw bad(pos, "corrupt bag: index record before any chunk");
      if (static_cast<std::uint64_t>(count) * 12 != dlen)
        throw bad(pos, "corrupt bag: index record of " + std::to_string(count) + " entries holds " + std::to_string(dlen) +
                           " bytes");
      data.resize(dlen);
      in.read(data_pos, data.data(), dlen);
      RawChunk& c = scan.chunk_list.back();
      indexed_connections.insert(conn);
      for (std::uint32_t i = 0; i < count; ++i) {
        const std::uint32_t off = u32(data.data() + 12 * i + 8);
        if (off >= c.size)
          throw bad(data_pos + 12 * i, "corrupt bag: index entry points at byte " + std::to_string(off) +
                                           " of a chunk of " + std::to_string(c.size) + " bytes");
        c.offsets.push_back(off);
      }
    } else if (h.op == kConnection) {
      std::uint32_t conn = 0;
      if (!field_u32(h, "conn", conn) || !h.get("topic")) throw bad(pos, "corrupt bag: connection record without conn or topic");
      data.resize(dlen);
      in.read(data_pos, data.data(), dlen);
      Header d;
      if (const std::string e = parse_header(data.data(), dlen, d); !e.empty() && e != "record without an op code")
        throw bad(data_pos, "corrupt bag: connection record: " + e);
      if (!d.get("type") || !d.get("md5sum")) throw bad(data_pos, "corrupt bag: connection record without type or md5sum");
      connections.insert(conn);
    } else if (h.op == kChunkInfo) {
      std::uint32_t ver = 0, count = 0;
      std::uint64_t cpos = 0;
      if (!field_u32(h, "ver", ver) || !field_u64(h, "chunk_pos", cpos) || !field_u32(h, "count", count) || ver != 1)
        throw bad(pos, "corrupt bag: chunk-info record without ver=1, chunk_pos or count");
      if (!chunk_starts.count(cpos))
        throw bad(pos, "corrupt bag: chunk-info record points at byte " + std::to_string(cpos) + ", not at a chunk");
      if (static_cast<std::uint64_t>(count) * 8 != dlen)
        throw bad(pos, "corrupt bag: chunk-info record of " + std::to_string(count) + " entries holds " +
                           std::to_string(dlen) + " bytes");
      ++chunk_infos;
    } else {
      throw bad(pos, "corrupt bag: unexpected record op code " + std::to_string(h.op) + " at the top level");
    }
    pos = data_pos + dlen;
  }
  if (first) throw FileError::whole(name, "truncated bag: no bag header record");
  if (scan.chunk_list.size() != scan.chunk_count || chunk_infos != scan.chunk_count)
    throw FileError::whole(name, "corrupt bag: header announces " + std::to_string(scan.chunk_count) + " chunks, file holds " +
                                     std::to_string(scan.chunk_list.size()) + " chunks and " +
                                     std::to_string(chunk_infos) + " chunk-info records");
  if (connections.size() != scan.conn_count)
    throw FileError::whole(name, "corrupt bag: header announces " + std::to_string(scan.conn_count) +
                                     " connections, file holds " + std::to_string(connections.size()));
  for (const std::uint32_t c : indexed_connections)
    if (!connections.count(c))
      throw FileError::whole(name, "corrupt bag: index refers to connection " + std::to_string(c) + ", which has no record");
  return scan;
}

void verify_chunks(const std::filesystem::path& path, const RawScan& scan) {
  const std::string name = path.string();
  File in(path);
  std::vector<char> raw, plain;
  for (const RawChunk& c : scan.chunk_list) {
    auto bad = [&](const std::string& what) { return FileError::at_byte(name, c.pos, "corrupt bag: chunk: " + what); };
    raw.resize(c.data_len);
    in.read(c.data_pos, raw.data(), c.data_len);
    if (c.compression == "none") {
      plain.swap(raw);
    } else {
      // The declared size is trusted only within reason: a damaged header must be an error, not a 4 GiB allocation.
      // (rosbag writes chunks of ≈ 768 KiB; one message larger than that gets a chunk of its own. LZ4 expands at
      // most 255×.)
      constexpr std::uint64_t kMaxChunk = 1ull << 30;
      if (c.size > kMaxChunk || (c.compression == "lz4" && c.size > 255ull * c.data_len + 64))
        throw bad("declares " + std::to_string(c.size) + " bytes uncompressed from " + std::to_string(c.data_len) +
                  " compressed: not a plausible chunk");
      plain.assign(c.size, 0);
      unsigned int out_len = c.size;
      if (c.compression == "bz2") {
        const int rc = BZ2_bzBuffToBuffDecompress(plain.data(), &out_len, raw.data(), c.data_len, 0, 0);
        if (rc != BZ_OK) throw bad("bz2 data does not decompress (error " + std::to_string(rc) + ")");
      } else {
        const int rc = roslz4_buffToBuffDecompress(raw.data(), c.data_len, plain.data(), &out_len);
        if (rc != ROSLZ4_OK) throw bad("lz4 data does not decompress (error " + std::to_string(rc) + ")");
      }
      if (out_len != c.size)
        throw bad("decompresses to " + std::to_string(out_len) + " bytes, declares " + std::to_string(c.size));
    }
    // rosbag reads, at each indexed offset, records (connection records skipped) up to a message-data record.
    for (const std::uint32_t off0 : c.offsets) {
      std::uint64_t off = off0;
      for (;;) {
        if (plain.size() - off < 4) throw bad("indexed record at byte " + std::to_string(off) + " cut short");
        const std::uint32_t hlen = u32(plain.data() + off);
        if (hlen > plain.size() - off - 4 || plain.size() - off - 4 - hlen < 4)
          throw bad("indexed record at byte " + std::to_string(off) + ": header runs past the chunk");
        const std::uint32_t dlen = u32(plain.data() + off + 4 + hlen);
        if (dlen > plain.size() - off - 8 - hlen)
          throw bad("indexed record at byte " + std::to_string(off) + ": data runs past the chunk");
        Header h;
        if (const std::string e = parse_header(plain.data() + off + 4, hlen, h); !e.empty())
          throw bad("indexed record at byte " + std::to_string(off) + ": " + e);
        if (h.op == kMsgData) break;
        if (h.op != kConnection)
          throw bad("indexed record at byte " + std::to_string(off) + " has op code " + std::to_string(h.op));
        off += 8ull + hlen + dlen;
      }
    }
    if (c.compression == "none") plain.swap(raw);
  }
}

}  // namespace wiln::bag::detail

// PCD v0.7 reader (DATA ascii, binary, binary_compressed) and binary writer.
// binary_compressed = u32 compressed size, u32 uncompressed size, then LZF data that expands to a
// structure-of-arrays body: all points' values of field 0, then of field 1, ... (PCL's layout).
#include <charconv>
#include <optional>

#include "wiln/core/io/detail.hpp"

namespace wiln::io::detail {
namespace {

struct Field {
  std::string name;
  Scalar type = Scalar::F32;
  std::uint64_t count = 1;
  int slot = -1;
  bool rgb = false;  // packed 8-bit colour in a 4-byte field: unpacked to "color" (3: r g b in 0..255)
};

std::optional<Scalar> pcd_type(char t, std::uint64_t size) {
  if (t == 'F' && size == 4) return Scalar::F32;
  if (t == 'F' && size == 8) return Scalar::F64;
  if (t == 'I' && size == 1) return Scalar::I8;
  if (t == 'I' && size == 2) return Scalar::I16;
  if (t == 'I' && size == 4) return Scalar::I32;
  if (t == 'I' && size == 8) return Scalar::I64;
  if (t == 'U' && size == 1) return Scalar::U8;
  if (t == 'U' && size == 2) return Scalar::U16;
  if (t == 'U' && size == 4) return Scalar::U32;
  if (t == 'U' && size == 8) return Scalar::U64;
  return std::nullopt;
}

// LZF (liblzf's format, as PCL uses it). Every read and write is bounds-checked; returns false on any
// inconsistency (a back-reference before the start, a run past either end, output not exactly `out.size()`).
bool lzf_decompress(const unsigned char* in, std::size_t in_len, std::vector<unsigned char>& out) {
  std::size_t ip = 0, op = 0;
  const std::size_t out_len = out.size();
  while (ip < in_len) {
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {  // literal run of ctrl + 1 bytes
      const std::size_t len = ctrl + 1;
      if (len > in_len - ip || len > out_len - op) return false;
      std::memcpy(out.data() + op, in + ip, len);
      ip += len;
      op += len;
    } else {  // back-reference: length (ctrl >> 5) + 2, offset ((ctrl & 31) << 8 | next) + 1
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_len) return false;
        len += in[ip++];
      }
      len += 2;
      if (ip >= in_len) return false;
      const std::size_t back = ((static_cast<std::size_t>(ctrl & 31) << 8) | in[ip++]) + 1;
      if (back > op || len > out_len - op) return false;
      // Byte by byte: source and destination may overlap (run-length style references).
      for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];
    }
  }
  return op == out_len;
}

std::uint32_t pack_bits(double v, Scalar t) {
  if (t == Scalar::F32) {
    const float f = static_cast<float>(v);  // exact: v came from a float
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
  }
  return static_cast<std::uint32_t>(v);
}

}  // namespace

PointCloud read_pcd(std::string_view data, const std::string& name, const ReadOptions& opt, ReadStats* stats) {
  if (data.empty()) throw FileError::whole(name, "empty file");
  TextCursor cur(data, name);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::vector<Field> fields;
  std::vector<std::uint64_t> sizes, counts;
  std::vector<char> types;
  std::optional<std::uint64_t> width, height, points;
  std::string mode;
  double header_stamp = 0.0;
  std::string frame;
  std::uint64_t fields_line = 0, points_line = 0;
  auto need_u64 = [&](std::string_view t, const char* what) {
    std::uint64_t v;
    if (!parse_u64(t, v)) cur.fail("bad " + std::string(what) + " " + quote(t));
    return v;
  };
  while (true) {
    if (!cur.next_line(line)) cur.fail("unexpected end of file in the PCD header (no DATA line)");
    split_ws(line, tok);
    if (tok.empty()) continue;
    const std::string_view kw = tok[0];
    if (kw.front() == '#') {
      // Our writer records the cloud's stamp and frame in comments.
      if (tok.size() >= 4 && tok[0] == "#" && tok[1] == "wiln") {
        double v;
        if (tok[2] == "stamp" && parse_double(tok[3], v)) header_stamp = v;
        if (tok[2] == "frame") frame = std::string(tok[3]);
      }
      continue;
    }
    if (kw == "VERSION") {
      continue;  // 0.5–0.7 share this layout
    } else if (kw == "FIELDS" || kw == "COLUMNS") {
      if (tok.size() < 2) cur.fail("FIELDS lists no field");
      if (tok.size() > 4097) cur.fail("too many fields");
      fields.clear();
      for (std::size_t i = 1; i < tok.size(); ++i) fields.push_back(Field{std::string(tok[i])});
      fields_line = cur.line();
    } else if (kw == "SIZE") {
      sizes.clear();
      for (std::size_t i = 1; i < tok.size(); ++i) sizes.push_back(need_u64(tok[i], "SIZE"));
    } else if (kw == "TYPE") {
      types.clear();
      for (std::size_t i = 1; i < tok.size(); ++i) {
        if (tok[i].size() != 1) cur.fail("bad TYPE " + quote(tok[i]) + " (expected I, U or F)");
        types.push_back(tok[i][0]);
      }
    } else if (kw == "COUNT") {
      counts.clear();
      for (std::size_t i = 1; i < tok.size(); ++i) counts.push_back(need_u64(tok[i], "COUNT"));
    } else if (kw == "WIDTH") {
      if (tok.size() != 2) cur.fail("expected 'WIDTH <n>'");
      width = need_u64(tok[1], "WIDTH");
    } else if (kw == "HEIGHT") {
      if (tok.size() != 2) cur.fail("expected 'HEIGHT <n>'");
      height = need_u64(tok[1], "HEIGHT");
    } else if (kw == "VIEWPOINT") {
      if (tok.size() != 8) cur.fail("expected 'VIEWPOINT tx ty tz qw qx qy qz'");
      for (std::size_t i = 1; i < 8; ++i) {
        double v;
        if (!parse_double(tok[i], v)) cur.fail("bad VIEWPOINT value " + quote(tok[i]));
      }
    } else if (kw == "POINTS") {
      if (tok.size() != 2) cur.fail("expected 'POINTS <n>'");
      points = need_u64(tok[1], "POINTS");
      points_line = cur.line();
    } else if (kw == "DATA") {
      if (tok.size() != 2) cur.fail("expected 'DATA ascii|binary|binary_compressed'");
      mode = lower(tok[1]);
      if (mode != "ascii" && mode != "binary" && mode != "binary_compressed")
        cur.fail("unknown DATA mode " + quote(tok[1]));
      break;
    } else {
      cur.fail("unknown PCD header line " + quote(line));
    }
  }
  const std::uint64_t data_line = cur.line();
  if (fields.empty()) cur.fail("PCD header has no FIELDS line");
  if (sizes.size() != fields.size()) cur.fail("SIZE lists " + std::to_string(sizes.size()) + " entries for " +
                                              std::to_string(fields.size()) + " fields");
  if (types.size() != fields.size()) cur.fail("TYPE lists " + std::to_string(types.size()) + " entries for " +
                                              std::to_string(fields.size()) + " fields");
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (counts.size() != fields.size()) cur.fail("COUNT lists " + std::to_string(counts.size()) + " entries for " +
                                               std::to_string(fields.size()) + " fields");
  if (!width) cur.fail("PCD header has no WIDTH line");
  if (!height) height = 1;
  if (*height != 0 && *width > UINT64_MAX / *height) cur.fail("WIDTH × HEIGHT overflows");
  const std::uint64_t wh = *width * *height;
  if (!points) points = wh;
  if (*points != wh)
    throw FileError::at_line(name, points_line, "POINTS " + std::to_string(*points) + " differs from WIDTH × HEIGHT = " +
                                                    std::to_string(wh));

  CloudBuilder b(name);
  std::uint64_t point_size = 0, components = 0;
  for (std::size_t f = 0; f < fields.size(); ++f) {
    Field& fd = fields[f];
    const auto t = pcd_type(types[f], sizes[f]);
    if (!t)
      throw FileError::at_line(name, fields_line, "field '" + fd.name + "': unknown type " + std::string(1, types[f]) +
                                                      std::to_string(sizes[f]));
    if (counts[f] == 0 || counts[f] > 4096)
      throw FileError::at_line(name, fields_line, "field '" + fd.name + "': bad COUNT " + std::to_string(counts[f]));
    fd.type = *t;
    fd.count = counts[f];
    point_size += size_of(fd.type) * fd.count;
    components += fd.count;
    if (components > 65536) throw FileError::at_line(name, fields_line, "too many values per point");
    const std::string l = lower(fd.name);
    const int c = static_cast<int>(fd.count);
    if (fd.name == "_") {
      fd.slot = b.add_skip(c);  // PCL's padding
    } else if ((l == "rgb" || l == "rgba") && fd.count == 1 && size_of(fd.type) == 4) {
      fd.rgb = true;
      fd.slot = b.add_as("color", 3, false);
    } else if (l == "t" && is_integer(fd.type)) {
      fd.slot = b.add(fd.name, c, TimeUnit::Nanoseconds);  // Ouster's uint32 "t": ns within the sweep
    } else {
      fd.slot = b.add(fd.name, c);
    }
  }
  const std::size_t body = cur.offset();
  const std::uint64_t avail = data.size() - body;
  auto put = [&](const Field& fd, PointCloud::Index i, std::uint64_t c, double v) {
    if (fd.rgb) {
      const std::uint32_t u = pack_bits(v, fd.type);
      b.set(fd.slot, i, (u >> 16) & 0xff);
      b.set(fd.slot + 1, i, (u >> 8) & 0xff);
      b.set(fd.slot + 2, i, u & 0xff);
    } else {
      b.set(fd.slot + static_cast<int>(c), i, v);
    }
  };
  const auto n64 = *points;

  if (mode == "ascii") {
    check_count(name, n64, components, avail, data_line, true, "POINTS");
    b.allocate(static_cast<PointCloud::Index>(n64));
    for (std::uint64_t r = 0; r < n64; ++r) {
      do {
        if (!cur.next_line(line))
          cur.fail("unexpected end of file: header promises " + std::to_string(n64) + " points, found " +
                   std::to_string(r));
        split_ws(line, tok);
      } while (tok.empty());
      if (tok.size() != components)
        cur.fail("point has " + std::to_string(tok.size()) + " values, expected " + std::to_string(components));
      std::size_t k = 0;
      for (const auto& fd : fields)
        for (std::uint64_t c = 0; c < fd.count; ++c, ++k) {
          double v;
          if (!parse_double(tok[k], v)) cur.fail("bad number " + quote(tok[k]) + " in field '" + fd.name + "'");
          put(fd, static_cast<PointCloud::Index>(r), c, v);
        }
    }
    if (!cur.only_space_left()) cur.fail("trailing data after the last point");
  } else if (mode == "binary") {
    check_count(name, n64, point_size, avail, body, false, "POINTS");
    b.allocate(static_cast<PointCloud::Index>(n64));
    const auto* p = reinterpret_cast<const unsigned char*>(data.data()) + body;
    for (std::uint64_t r = 0; r < n64; ++r)
      for (const auto& fd : fields) {
        const std::size_t s = size_of(fd.type);
        for (std::uint64_t c = 0; c < fd.count; ++c, p += s) put(fd, static_cast<PointCloud::Index>(r), c, load_scalar(p, fd.type, false));
      }
    const std::uint64_t used = n64 * point_size;
    if (used != avail)
      throw FileError::at_byte(name, body + used, std::to_string(avail - used) + " bytes of trailing data after the last point");
  } else {
    if (avail < 8) throw FileError::at_byte(name, body, "truncated binary_compressed body (no size words)");
    const auto* p = reinterpret_cast<const unsigned char*>(data.data()) + body;
    const auto csize = static_cast<std::uint64_t>(load_scalar(p, Scalar::U32, false));
    const auto usize = static_cast<std::uint64_t>(load_scalar(p + 4, Scalar::U32, false));
    if (csize > avail - 8)
      throw FileError::at_byte(name, body, "compressed size " + std::to_string(csize) + " exceeds the " +
                                               std::to_string(avail - 8) + " bytes that follow");
    if (point_size != 0 && n64 > UINT64_MAX / point_size) throw FileError::at_line(name, points_line, "POINTS overflows");
    if (usize != n64 * point_size)
      throw FileError::at_byte(name, body + 4, "uncompressed size " + std::to_string(usize) + " does not match POINTS × point size = " +
                                                   std::to_string(n64 * point_size));
    // LZF expands at most 88× (a 3-byte reference covers 264 bytes): anything beyond is corrupt, and
    // checking it first keeps a 100-byte file from allocating gigabytes.
    if (usize > csize * 88 + 32)
      throw FileError::at_byte(name, body, "uncompressed size " + std::to_string(usize) + " is impossible for " +
                                               std::to_string(csize) + " compressed bytes");
    std::vector<unsigned char> raw(static_cast<std::size_t>(usize));
    if (usize > 0 && !lzf_decompress(p + 8, static_cast<std::size_t>(csize), raw))
      throw FileError::at_byte(name, body + 8, "corrupt LZF data");
    if (usize == 0 && csize != 0) throw FileError::at_byte(name, body + 8, "compressed data for an empty cloud");
    const std::uint64_t used = 8 + csize;
    for (std::uint64_t k = used; k < avail; ++k)
      if (!is_space(data[body + k]))
        throw FileError::at_byte(name, body + used, std::to_string(avail - used) + " bytes of trailing data after the compressed body");
    b.allocate(static_cast<PointCloud::Index>(n64));
    std::size_t off = 0;  // start of the current field's block
    for (const auto& fd : fields) {
      const std::size_t s = size_of(fd.type);
      for (std::uint64_t r = 0; r < n64; ++r)
        for (std::uint64_t c = 0; c < fd.count; ++c, off += s)
          put(fd, static_cast<PointCloud::Index>(r), c, load_scalar(raw.data() + off, fd.type, false));
    }
  }
  PointCloud cloud = b.finish(opt, stats, header_stamp);
  cloud.frame = frame;
  return cloud;
}

std::string write_pcd(const PointCloud& cloud) {
  std::string fields = "FIELDS x y z", size = "SIZE 4 4 4", type = "TYPE F F F", count = "COUNT 1 1 1";
  std::vector<std::pair<std::string, int>> names = {{"x", 1}, {"y", 1}, {"z", 1}};
  for (const auto& d : cloud.descriptors()) {
    check_writable_name(d.name);
    if (d.name == descriptor::kNormals && d.dim() == 3) {
      for (const char* c : {"normal_x", "normal_y", "normal_z"}) names.push_back({c, 1});
    } else {
      // PCD readers give these names a meaning of their own (padding, packed colour): refuse, not corrupt.
      const std::string l = lower(d.name);
      if (l == "_" || ((l == "rgb" || l == "rgba") && d.dim() == 1))
        throw Error("cannot write descriptor '" + d.name + "' to PCD: the name is reserved (padding / packed colour)");
      names.push_back({d.name, d.dim()});
    }
    if (d.name == descriptor::kNormals && d.dim() == 3) {
      fields += " normal_x normal_y normal_z";
      size += " 4 4 4";
      type += " F F F";
      count += " 1 1 1";
    } else {
      // A multi-dimensional descriptor is one field with COUNT = dim (PCD's own way, e.g. PCL's FPFH).
      fields.append(" ").append(d.name);
      size += " 4";
      type += " F";
      count.append(" ").append(std::to_string(d.dim()));
    }
  }
  check_fields_read_back(names, cloud);
  std::string h = "# .PCD v0.7 - Point Cloud Data file format (written by wiln)\n";
  if (cloud.stamp != 0.0) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, cloud.stamp);
    h += "# wiln stamp " + std::string(buf, r.ptr) + "\n";
  }
  if (!cloud.frame.empty()) {
    check_writable_name(cloud.frame);
    h += "# wiln frame " + cloud.frame + "\n";
  }
  const std::string n = std::to_string(cloud.size());
  // Built by append: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string&&.
  h.append("VERSION 0.7\n");
  for (const std::string* part : {&fields, &size, &type, &count}) h.append(*part).append("\n");
  h.append("WIDTH ").append(n).append("\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS ").append(n).append("\nDATA binary\n");
  return binary_float_records(h, cloud);
}

}  // namespace wiln::io::detail

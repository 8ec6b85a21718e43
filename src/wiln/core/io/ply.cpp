// PLY reader (ascii, binary_little_endian, binary_big_endian) and binary little-endian PLY writer.
// Only the "vertex" element becomes points; other elements (faces, edges, ...) are parsed just enough to skip
// them, so that a truncated face list is still reported and a trailing garbage line is still caught.
#include <charconv>
#include <cstdio>
#include <optional>

#include "wiln/core/io/detail.hpp"

namespace wiln::io::detail {
namespace {

enum class PlyFormat { Ascii, BinaryLE, BinaryBE };

struct Property {
  std::string name;
  Scalar type = Scalar::F32;
  bool list = false;
  Scalar count_type = Scalar::U8;
  int slot = -1;  // CloudBuilder slot (vertex scalars only)
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::uint64_t line = 0;
  std::vector<Property> props;
  bool fixed_size() const {
    for (const auto& p : props)
      if (p.list) return false;
    return true;
  }
  std::uint64_t min_row_bytes() const {
    std::uint64_t s = 0;
    for (const auto& p : props) s += size_of(p.list ? p.count_type : p.type);
    return s;
  }
};

std::optional<Scalar> ply_type(std::string_view t) {
  if (t == "char" || t == "int8") return Scalar::I8;
  if (t == "uchar" || t == "uint8") return Scalar::U8;
  if (t == "short" || t == "int16") return Scalar::I16;
  if (t == "ushort" || t == "uint16") return Scalar::U16;
  if (t == "int" || t == "int32") return Scalar::I32;
  if (t == "uint" || t == "uint32") return Scalar::U32;
  if (t == "float" || t == "float32") return Scalar::F32;
  if (t == "double" || t == "float64") return Scalar::F64;
  return std::nullopt;
}

// Reads a list length; rejects a negative or non-integer count (a float count type is legal but odd).
std::uint64_t list_length(double v, const std::string& name, std::uint64_t where, bool text) {
  if (!(v >= 0.0 && v < 1e15) || v != static_cast<double>(static_cast<std::uint64_t>(v))) {
    const std::string msg = "bad list length " + std::to_string(v);
    throw text ? FileError::at_line(name, where, msg) : FileError::at_byte(name, where, msg);
  }
  return static_cast<std::uint64_t>(v);
}

}  // namespace

PointCloud read_ply(std::string_view data, const std::string& name, const ReadOptions& opt, ReadStats* stats) {
  if (data.empty()) throw FileError::whole(name, "empty file");
  TextCursor cur(data, name);
  std::string_view line;
  if (!cur.next_line(line) || trim(line) != "ply") cur.fail("not a PLY file (first line is not 'ply')");

  std::optional<PlyFormat> format;
  std::vector<Element> elements;
  std::vector<std::string_view> tok;
  double header_stamp = 0.0;
  std::string frame;
  bool ended = false;
  while (cur.next_line(line)) {
    split_ws(line, tok);
    if (tok.empty()) continue;
    const std::string_view kw = tok[0];
    if (kw == "comment" || kw == "obj_info") {
      // Our own writer records the cloud's stamp and frame here.
      if (tok.size() >= 4 && kw == "comment" && tok[1] == "wiln") {
        double v;
        if (tok[2] == "stamp" && parse_double(tok[3], v)) header_stamp = v;
        if (tok[2] == "frame") frame = std::string(tok[3]);
      }
      continue;
    }
    if (kw == "format") {
      if (tok.size() != 3) cur.fail("expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      if (tok[1] == "ascii") format = PlyFormat::Ascii;
      else if (tok[1] == "binary_little_endian") format = PlyFormat::BinaryLE;
      else if (tok[1] == "binary_big_endian") format = PlyFormat::BinaryBE;
      else cur.fail("unknown PLY format " + quote(tok[1]));
      if (tok[2] != "1.0" && tok[2] != "1") cur.fail("unsupported PLY version " + quote(tok[2]));
    } else if (kw == "element") {
      std::uint64_t n = 0;
      if (tok.size() != 3 || !parse_u64(tok[2], n)) cur.fail("expected 'element <name> <count>'");
      elements.push_back(Element{std::string(tok[1]), n, cur.line(), {}});
    } else if (kw == "property") {
      if (elements.empty()) cur.fail("property before any element");
      Property p;
      if (tok.size() >= 2 && tok[1] == "list") {
        if (tok.size() != 5) cur.fail("expected 'property list <count type> <item type> <name>'");
        const auto ct = ply_type(tok[2]);
        const auto it = ply_type(tok[3]);
        if (!ct) cur.fail("unknown PLY type " + quote(tok[2]));
        if (!it) cur.fail("unknown PLY type " + quote(tok[3]));
        p.list = true;
        p.count_type = *ct;
        p.type = *it;
        p.name = std::string(tok[4]);
      } else {
        if (tok.size() != 3) cur.fail("expected 'property <type> <name>'");
        const auto t = ply_type(tok[1]);
        if (!t) cur.fail("unknown PLY type " + quote(tok[1]));
        p.type = *t;
        p.name = std::string(tok[2]);
      }
      elements.back().props.push_back(std::move(p));
    } else if (kw == "end_header") {
      ended = true;
      break;
    } else {
      cur.fail("unknown PLY header line " + quote(line));
    }
  }
  if (!ended) cur.fail("unexpected end of file in the header (no end_header)");
  if (!format) throw FileError::whole(name, "PLY header has no 'format' line");

  Element* vertex = nullptr;
  for (auto& e : elements)
    if (e.name == "vertex") {
      if (vertex) throw FileError::at_line(name, e.line, "second 'vertex' element");
      vertex = &e;
    }
  if (!vertex) throw FileError::whole(name, "PLY file has no 'vertex' element");

  CloudBuilder b(name);
  for (auto& p : vertex->props) {
    if (p.list) continue;
    p.slot = b.add(p.name);
  }
  const std::size_t body = cur.offset();
  const std::uint64_t avail = data.size() - body;
  // Each vertex costs at least min_row_bytes in binary, and at least one character per value in ascii
  // (a loose bound: it only keeps absurd counts from allocating; parsing reports the precise problem).
  if (*format == PlyFormat::Ascii)
    check_count(name, vertex->count, vertex->props.size(), avail, vertex->line, true, "element vertex");
  else
    check_count(name, vertex->count, vertex->min_row_bytes(), avail, body, false, "element vertex");
  b.allocate(static_cast<PointCloud::Index>(vertex->count));

  if (*format == PlyFormat::Ascii) {
    for (const auto& e : elements) {
      const bool is_vertex = &e == vertex;
      if (!is_vertex) check_count(name, e.count, 1, cur.remaining(), e.line, true, ("element " + e.name).c_str());
      for (std::uint64_t r = 0; r < e.count; ++r) {
        // One record per line; blank lines are tolerated.
        do {
          if (!cur.next_line(line))
            cur.fail("unexpected end of file: element '" + e.name + "' promises " + std::to_string(e.count) +
                     " rows, found " + std::to_string(r));
          split_ws(line, tok);
        } while (tok.empty());
        std::size_t k = 0;
        for (const auto& p : e.props) {
          if (k >= tok.size())
            cur.fail("row of element '" + e.name + "' ends before property '" + p.name + "'");
          double v;
          if (!parse_double(tok[k], v)) cur.fail("bad number " + quote(tok[k]) + " for property '" + p.name + "'");
          ++k;
          if (p.list) {
            const std::uint64_t len = list_length(v, name, cur.line(), true);
            if (len > tok.size() - k) cur.fail("list property '" + p.name + "' promises " + std::to_string(len) +
                                               " items, the line holds fewer");
            for (std::uint64_t j = 0; j < len; ++j, ++k)
              if (!parse_double(tok[k], v)) cur.fail("bad number " + quote(tok[k]) + " in list '" + p.name + "'");
          } else if (is_vertex) {
            b.set(p.slot, static_cast<PointCloud::Index>(r), v);
          }
        }
        if (k != tok.size())
          cur.fail("row of element '" + e.name + "' has " + std::to_string(tok.size() - k) + " extra values");
      }
    }
    if (!cur.only_space_left()) cur.fail("trailing data after the last element");
  } else {
    const bool be = *format == PlyFormat::BinaryBE;
    const auto* base = reinterpret_cast<const unsigned char*>(data.data());
    std::size_t pos = body;
    const std::size_t end = data.size();
    for (const auto& e : elements) {
      const bool is_vertex = &e == vertex;
      const std::uint64_t min_row = e.min_row_bytes();
      if (e.fixed_size()) {
        if (min_row > 0 && e.count > (end - pos) / min_row)
          throw FileError::at_byte(name, pos, "truncated body: element '" + e.name + "' needs " +
                                                  std::to_string(e.count) + " × " + std::to_string(min_row) +
                                                  " bytes, " + std::to_string(end - pos) + " remain");
        if (!is_vertex) {
          pos += static_cast<std::size_t>(e.count * min_row);
          continue;
        }
      } else if (!is_vertex) {
        check_count(name, e.count, min_row, end - pos, pos, false, ("element " + e.name).c_str());
      }
      for (std::uint64_t r = 0; r < e.count; ++r) {
        for (const auto& p : e.props) {
          if (p.list) {
            const std::size_t cs = size_of(p.count_type);
            if (end - pos < cs)
              throw FileError::at_byte(name, pos, "truncated body in list length of '" + p.name + "', row " +
                                                      std::to_string(r) + " of element '" + e.name + "'");
            const std::uint64_t len = list_length(load_scalar(base + pos, p.count_type, be), name, pos, false);
            pos += cs;
            const std::size_t is = size_of(p.type);
            if (len > (end - pos) / is)
              throw FileError::at_byte(name, pos, "truncated body in list '" + p.name + "', row " +
                                                      std::to_string(r) + " of element '" + e.name + "'");
            pos += static_cast<std::size_t>(len * is);
          } else {
            const std::size_t s = size_of(p.type);
            if (end - pos < s)
              throw FileError::at_byte(name, pos, "truncated body in property '" + p.name + "', row " +
                                                      std::to_string(r) + " of element '" + e.name + "'");
            if (is_vertex) b.set(p.slot, static_cast<PointCloud::Index>(r), load_scalar(base + pos, p.type, be));
            pos += s;
          }
        }
      }
    }
    // A trailing newline is common after binary bodies; anything else means the header undercounts.
    for (std::size_t i = pos; i < end; ++i)
      if (!is_space(data[i]))
        throw FileError::at_byte(name, pos, std::to_string(end - pos) + " bytes of trailing data after the last element");
  }
  PointCloud cloud = b.finish(opt, stats, header_stamp);
  cloud.frame = frame;
  return cloud;
}

// ---- writer ----
namespace {
std::string fmt_double(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}
}  // namespace

std::string write_ply(const PointCloud& cloud) {
  std::string h = "ply\nformat binary_little_endian 1.0\ncomment written by wiln\n";
  if (cloud.stamp != 0.0) h += "comment wiln stamp " + fmt_double(cloud.stamp) + "\n";
  if (!cloud.frame.empty()) {
    check_writable_name(cloud.frame);
    h += "comment wiln frame " + cloud.frame + "\n";
  }
  h += "element vertex " + std::to_string(cloud.size()) + "\n";
  std::vector<std::pair<std::string, int>> names = {{"x", 1}, {"y", 1}, {"z", 1}};
  for (const auto& d : cloud.descriptors()) {
    check_writable_name(d.name);
    if (d.name == descriptor::kNormals && d.dim() == 3) {
      for (const char* c : {"nx", "ny", "nz"}) names.push_back({c, 1});
    } else if (d.dim() == 1) {
      names.push_back({d.name, 1});
    } else {
      for (int k = 0; k < d.dim(); ++k) names.push_back({d.name + "_" + std::to_string(k), 1});
    }
  }
  check_fields_read_back(names, cloud);
  for (const auto& nm : names) h.append("property float ").append(nm.first).append("\n");
  h += "end_header\n";
  return binary_float_records(h, cloud);
}

}  // namespace wiln::io::detail

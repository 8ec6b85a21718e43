// Legacy ASCII VTK reader (POLYDATA as libpointmatcher writes it; UNSTRUCTURED_GRID's POINTS too).
// Parsed as a token stream over the in-memory buffer with from_chars: a 2.5 MB norlab scan takes a few ms.
#include <optional>

#include "wiln/core/io/detail.hpp"

namespace wiln::io::detail {
namespace {

struct Array {
  std::string name;  // as declared by the file
  int ncomp = 1;
  enum Kind { Generic, Normals, Explicit } kind = Generic;
  std::string target;  // Explicit: descriptor name
  bool is_direction = false;
  TimeUnit unit = TimeUnit::Seconds;
  std::vector<double> values;  // ncomp × n, point-major
};

bool known_type(std::string_view t) {
  static constexpr std::string_view kTypes[] = {"bit", "unsigned_char", "char", "unsigned_short", "short",
                                                "unsigned_int", "int", "unsigned_long", "long", "float",
                                                "double", "vtkIdType", "vtktypeint64", "vtktypeuint64"};
  for (auto k : kTypes)
    if (t == k) return true;
  return false;
}

}  // namespace

PointCloud read_vtk(std::string_view data, const std::string& name, const ReadOptions& opt, ReadStats* stats) {
  if (data.empty()) throw FileError::whole(name, "empty file");
  TextCursor cur(data, name);
  std::string_view line;
  if (!cur.next_line(line) || trim(line).substr(0, 5) != "# vtk")
    cur.fail("not a legacy VTK file (first line is not '# vtk DataFile Version ...')");
  if (!cur.next_line(line)) cur.fail("unexpected end of file: expected the title line");
  if (!cur.next_line(line)) cur.fail("unexpected end of file: expected ASCII or BINARY");
  const std::string enc = lower(trim(line));
  if (enc == "binary") cur.fail("binary legacy VTK is not supported (only ASCII)");
  if (enc != "ascii") cur.fail("expected ASCII, found " + quote(trim(line)));

  std::optional<std::uint64_t> npoints;
  std::vector<double> xyz;
  std::vector<Array> arrays;
  bool point_mode = false;      // inside POINT_DATA (attributes become descriptors)
  std::uint64_t attr_count = 0;  // tuples per attribute in the current POINT_DATA / CELL_DATA section
  bool in_attrs = false;
  bool dataset_seen = false;

  // Reads n×ncomp values into `out` (nullptr: validate and discard).
  auto read_values = [&](std::uint64_t count, std::uint64_t ncomp, std::vector<double>* out, const char* what) {
    if (ncomp == 0 || ncomp > 1024) cur.fail(std::string("bad component count for ") + what);
    // Each value needs at least one character (loose: it only stops absurd counts from allocating).
    check_count(name, count, ncomp, cur.remaining(), cur.line(), true, what);
    const std::size_t total = static_cast<std::size_t>(count * ncomp);
    if (out) out->resize(total);
    for (std::size_t i = 0; i < total; ++i) {
      const double v = cur.need_double(what);
      if (out) (*out)[i] = v;
    }
  };
  auto need_attrs = [&](std::string_view kw) {
    if (!in_attrs) cur.fail(std::string(kw) + " outside POINT_DATA / CELL_DATA");
  };

  std::string_view kw;
  while (cur.next_token(kw)) {
    if (kw == "DATASET") {
      const std::string_view type = cur.need_token("dataset type");
      if (type != "POLYDATA" && type != "UNSTRUCTURED_GRID")
        cur.fail("unsupported dataset " + quote(type) + " (POLYDATA or UNSTRUCTURED_GRID expected)");
      dataset_seen = true;
    } else if (kw == "POINTS") {
      if (!dataset_seen) cur.fail("POINTS before DATASET");
      if (npoints) cur.fail("second POINTS section");
      const std::uint64_t n = cur.need_u64("point count");
      const std::string_view type = cur.need_token("point type");
      if (!known_type(type)) cur.fail("unknown VTK type " + quote(type));
      read_values(n, 3, &xyz, "point coordinates");
      npoints = n;
    } else if (kw == "VERTICES" || kw == "LINES" || kw == "POLYGONS" || kw == "TRIANGLE_STRIPS" ||
               kw == "CELLS") {
      const std::uint64_t ncells = cur.need_u64("cell count");
      const std::uint64_t size = cur.need_u64("cell list size");
      if (size < ncells) cur.fail("cell list size smaller than the cell count");
      read_values(size, 1, nullptr, "cell list");
    } else if (kw == "CELL_TYPES") {
      read_values(cur.need_u64("cell count"), 1, nullptr, "cell types");
    } else if (kw == "POINT_DATA" || kw == "CELL_DATA") {
      const std::uint64_t n = cur.need_u64("attribute count");
      point_mode = kw == "POINT_DATA";
      if (point_mode) {
        if (!npoints) cur.fail("POINT_DATA before POINTS");
        if (n != *npoints)
          cur.fail("POINT_DATA " + std::to_string(n) + " does not match POINTS " + std::to_string(*npoints));
      }
      attr_count = n;
      in_attrs = true;
    } else if (kw == "SCALARS") {
      need_attrs(kw);
      Array a;
      a.name = std::string(cur.need_token("scalar name"));
      const std::string_view type = cur.need_token("scalar type");
      if (!known_type(type)) cur.fail("unknown VTK type " + quote(type));
      // Optional component count on the same line, then an optional LOOKUP_TABLE line.
      const std::uint64_t here = cur.line();
      TextCursor save = cur;
      std::string_view t;
      std::uint64_t nc = 1;
      if (cur.next_token(t) && cur.line() == here) {
        if (!parse_u64(t, nc)) cur.fail("bad component count " + quote(t));
      } else {
        cur = save;
      }
      save = cur;
      if (cur.next_token(t) && t == "LOOKUP_TABLE") cur.need_token("lookup table name");
      else cur = save;
      a.ncomp = static_cast<int>(std::min<std::uint64_t>(nc, 1u << 20));
      // libpointmatcher / norlab_icp_mapper store the in-sweep time "t" in nanoseconds.
      if (a.name == "t") a.unit = TimeUnit::Nanoseconds;
      read_values(attr_count, nc, point_mode ? &a.values : nullptr, "scalar values");
      if (point_mode) arrays.push_back(std::move(a));
    } else if (kw == "NORMALS" || kw == "VECTORS") {
      need_attrs(kw);
      Array a;
      a.name = std::string(cur.need_token("array name"));
      const std::string_view type = cur.need_token("array type");
      if (!known_type(type)) cur.fail("unknown VTK type " + quote(type));
      a.ncomp = 3;
      if (kw == "NORMALS") {
        a.kind = Array::Explicit;
        a.target = std::string(descriptor::kNormals);
        a.is_direction = true;
      } else if (a.name == "observationDirections" || a.name == descriptor::kObservationDirection) {
        a.kind = Array::Explicit;  // libpointmatcher's name for point → sensor vectors
        a.target = std::string(descriptor::kObservationDirection);
        a.is_direction = true;
      }
      read_values(attr_count, 3, point_mode ? &a.values : nullptr, "vector values");
      if (point_mode) arrays.push_back(std::move(a));
    } else if (kw == "TENSORS") {
      need_attrs(kw);
      Array a;
      a.name = std::string(cur.need_token("tensor name"));
      const std::string_view type = cur.need_token("tensor type");
      if (!known_type(type)) cur.fail("unknown VTK type " + quote(type));
      a.ncomp = 9;
      read_values(attr_count, 9, point_mode ? &a.values : nullptr, "tensor values");
      if (point_mode) arrays.push_back(std::move(a));
    } else if (kw == "COLOR_SCALARS") {
      need_attrs(kw);
      Array a;
      a.name = std::string(cur.need_token("color name"));
      const std::uint64_t nc = cur.need_u64("color component count");
      a.ncomp = static_cast<int>(std::min<std::uint64_t>(nc, 1u << 20));
      read_values(attr_count, nc, point_mode ? &a.values : nullptr, "color values");
      if (point_mode) arrays.push_back(std::move(a));
    } else if (kw == "TEXTURE_COORDINATES") {
      need_attrs(kw);
      Array a;
      a.name = std::string(cur.need_token("texture name"));
      const std::uint64_t nc = cur.need_u64("texture dimension");
      const std::string_view type = cur.need_token("texture type");
      if (!known_type(type)) cur.fail("unknown VTK type " + quote(type));
      a.ncomp = static_cast<int>(std::min<std::uint64_t>(nc, 1u << 20));
      read_values(attr_count, nc, point_mode ? &a.values : nullptr, "texture values");
      if (point_mode) arrays.push_back(std::move(a));
    } else if (kw == "LOOKUP_TABLE") {
      cur.need_token("lookup table name");
      read_values(cur.need_u64("lookup table size"), 4, nullptr, "lookup table");
    } else if (kw == "FIELD") {
      cur.need_token("field name");
      const std::uint64_t narrays = cur.need_u64("field array count");
      check_count(name, narrays, 8, cur.remaining(), cur.line(), true, "FIELD");
      for (std::uint64_t k = 0; k < narrays; ++k) {
        Array a;
        a.name = std::string(cur.need_token("field array name"));
        const std::uint64_t nc = cur.need_u64("field array components");
        const std::uint64_t nt = cur.need_u64("field array tuples");
        const std::string_view type = cur.need_token("field array type");
        if (!known_type(type) && type != "string") cur.fail("unknown VTK type " + quote(type));
        if (type == "string") cur.fail("string field arrays are not supported");
        a.ncomp = static_cast<int>(std::min<std::uint64_t>(nc, 1u << 20));
        // Only per-point arrays become descriptors; dataset-level field data is read and dropped.
        const bool keep = point_mode && in_attrs && npoints && nt == *npoints;
        if (a.name == "t") a.unit = TimeUnit::Nanoseconds;
        read_values(nt, nc, keep ? &a.values : nullptr, "field array values");
        if (keep) arrays.push_back(std::move(a));
      }
    } else if (kw == "METADATA") {
      // VTK ≥ 5 writes informational blocks ending at a blank line.
      std::string_view l;
      cur.next_line(l);  // rest of the METADATA line
      while (cur.next_line(l) && !trim(l).empty()) {
      }
    } else {
      cur.fail("unknown VTK keyword " + quote(kw));
    }
  }
  if (!npoints) throw FileError::whole(name, "VTK file has no POINTS section");

  CloudBuilder b(name);
  const int sx = b.add("x");
  b.add("y");
  b.add("z");
  std::vector<int> first_slot;
  for (const auto& a : arrays) {
    if (a.kind == Array::Explicit) first_slot.push_back(b.add_as(a.target, a.ncomp, a.is_direction));
    else first_slot.push_back(b.add(a.name, a.ncomp, a.unit));
  }
  const auto n = static_cast<PointCloud::Index>(*npoints);
  b.allocate(n);
  for (PointCloud::Index i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) b.set(sx + c, i, xyz[static_cast<std::size_t>(3 * i + c)]);
  for (std::size_t k = 0; k < arrays.size(); ++k) {
    const auto& a = arrays[k];
    for (PointCloud::Index i = 0; i < n; ++i)
      for (int c = 0; c < a.ncomp; ++c)
        b.set(first_slot[k] + c, i, a.values[static_cast<std::size_t>(i * a.ncomp + c)]);
  }
  return b.finish(opt, stats);
}

}  // namespace wiln::io::detail

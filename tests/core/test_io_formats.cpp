// Synthetic files for every variant the real data does not cover: PLY ascii / big-endian / every property
// type / list properties / extra elements; PCD ascii, binary, binary_compressed (own LZF encoder below);
// VTK attributes; CSV layouts; KITTI .bin; the invalid-point policy; format dispatch.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "test_io_helpers.hpp"
#include "test_support.hpp"
#include "wiln/core/io/io.hpp"

using namespace wiln;
using test::put;

namespace {

PointCloud read(const std::string& bytes, io::Format f, io::ReadStats* st = nullptr, bool keep = false) {
  io::ReadOptions o;
  o.keep_invalid = keep;
  return io::read_cloud_buffer(bytes, f, "synthetic", o, st);
}

// Greedy LZF encoder (liblzf's format), with back-references, so the decoder's every path is exercised.
std::string lzf_compress(const std::string& in) {
  std::string out, lit;
  auto flush = [&] {
    for (std::size_t k = 0; k < lit.size(); k += 32) {
      const std::size_t len = std::min<std::size_t>(32, lit.size() - k);
      out += static_cast<char>(len - 1);
      out.append(lit, k, len);
    }
    lit.clear();
  };
  std::size_t i = 0;
  const std::size_t n = in.size();
  while (i < n) {
    std::size_t best = 0, off = 0;
    for (std::size_t j = i > 8191 ? i - 8191 : 0; j < i; ++j) {
      std::size_t l = 0;
      while (i + l < n && l < 264 && in[j + l] == in[i + l]) ++l;
      if (l > best) {
        best = l;
        off = i - j - 1;
      }
    }
    if (best >= 3) {
      flush();
      const std::size_t len = best - 2;
      if (len < 7) {
        out += static_cast<char>((len << 5) | (off >> 8));
      } else {
        out += static_cast<char>((7 << 5) | (off >> 8));
        out += static_cast<char>(len - 7);
      }
      out += static_cast<char>(off & 0xff);
      i += best;
    } else {
      lit += in[i++];
    }
  }
  flush();
  return out;
}

}  // namespace

// ---------------- PLY ----------------

TEST(IoPly, AsciiAllTypesCommentsAndOtherElements) {
  const std::string f =
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info anything\r\n"
      "element vertex 3\r\n"
      "property double x\nproperty float32 y\nproperty int z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property uchar intensity\nproperty char c\nproperty short s\nproperty ushort us\nproperty uint u\n"
      "property int8 i8\nproperty uint8 u8\nproperty int16 i16\nproperty uint16 u16\nproperty int32 i32\n"
      "property uint32 u32\nproperty float64 f64\n"
      "element face 2\nproperty list uchar int vertex_indices\n"
      "end_header\n"
      "1.5 2.25 -3 0 0 1 200 -5 -300 60000 4000000000 -1 2 -3 4 -5 6 7.125\n"
      "\n"
      "0 0 0 1 0 0 1 1 1 1 1 1 1 1 1 1 1 1\n"
      "-1e3 +4 7 0 1 0 255 0 0 0 0 0 0 0 0 0 0 -0.5\n"
      "3 0 1 2\n"
      "4 0 1 2 0\n";
  io::ReadStats st;
  const PointCloud c = read(f, io::Format::Ply, &st);
  EXPECT_EQ(st.points_in_file, 3);
  EXPECT_EQ(st.dropped_zero, 1);
  ASSERT_EQ(c.size(), 2);
  EXPECT_FLOAT_EQ(c.point(0).x(), 1.5f);
  EXPECT_FLOAT_EQ(c.point(0).y(), 2.25f);
  EXPECT_FLOAT_EQ(c.point(0).z(), -3.0f);
  EXPECT_FLOAT_EQ(c.point(1).x(), -1000.0f);
  EXPECT_FLOAT_EQ(c.point(1).y(), 4.0f);
  ASSERT_TRUE(c.has("normals"));
  EXPECT_TRUE(c.find("normals")->is_direction);
  EXPECT_FLOAT_EQ(c.descriptor("normals")(2, 0), 1.0f);
  EXPECT_FLOAT_EQ(c.descriptor("normals")(1, 1), 1.0f);
  EXPECT_FLOAT_EQ(c.descriptor("intensity")(0, 0), 200.0f);
  EXPECT_FLOAT_EQ(c.descriptor("c")(0, 0), -5.0f);
  EXPECT_FLOAT_EQ(c.descriptor("s")(0, 0), -300.0f);
  EXPECT_FLOAT_EQ(c.descriptor("us")(0, 0), 60000.0f);
  EXPECT_FLOAT_EQ(c.descriptor("u")(0, 0), 4e9f);
  EXPECT_FLOAT_EQ(c.descriptor("f64")(0, 0), 7.125f);
  EXPECT_FLOAT_EQ(c.descriptor("f64")(0, 1), -0.5f);
  EXPECT_EQ(c.descriptors().size(), 1u + 1u + 11u);  // normals, intensity, 11 others
}

namespace {
struct TypeCase {
  const char* name;
  std::size_t size;
};
const TypeCase kPlyTypes[] = {{"char", 1},  {"uchar", 1}, {"short", 2},  {"ushort", 2},  {"int", 4},
                              {"uint", 4},  {"float", 4}, {"double", 8}, {"int8", 1},    {"uint8", 1},
                              {"int16", 2}, {"uint16", 2}, {"int32", 4}, {"uint32", 4},  {"float32", 4},
                              {"float64", 8}};

// Appends value v (small non-negative integer, representable in every type) as the named PLY type.
void put_typed(std::string& out, const std::string& t, int v, bool be) {
  if (t == "char" || t == "int8") put<std::int8_t>(out, static_cast<std::int8_t>(v), be);
  else if (t == "uchar" || t == "uint8") put<std::uint8_t>(out, static_cast<std::uint8_t>(v), be);
  else if (t == "short" || t == "int16") put<std::int16_t>(out, static_cast<std::int16_t>(-v), be);
  else if (t == "ushort" || t == "uint16") put<std::uint16_t>(out, static_cast<std::uint16_t>(v * 300), be);
  else if (t == "int" || t == "int32") put<std::int32_t>(out, -v * 100000, be);
  else if (t == "uint" || t == "uint32") put<std::uint32_t>(out, static_cast<std::uint32_t>(v) * 100000u, be);
  else if (t == "float" || t == "float32") put<float>(out, static_cast<float>(v) + 0.25f, be);
  else put<double>(out, static_cast<double>(v) + 0.125, be);
}
double expected_typed(const std::string& t, int v) {
  if (t == "short" || t == "int16") return -v;
  if (t == "ushort" || t == "uint16") return v * 300;
  if (t == "int" || t == "int32") return -v * 100000;
  if (t == "uint" || t == "uint32") return v * 100000.0;
  if (t == "float" || t == "float32") return v + 0.25;
  if (t == "double" || t == "float64") return v + 0.125;
  return v;
}
}  // namespace

TEST(IoPly, BinaryBothEndiannessEveryTypeAsXyz) {
  // Each type in turn as the type of x, y and z, plus a list property inside the vertex element (skipped)
  // and a face element after it.
  for (const bool be : {false, true}) {
    for (const auto& t : kPlyTypes) {
      SCOPED_TRACE(std::string(t.name) + (be ? " big-endian" : " little-endian"));
      std::string f = std::string("ply\nformat ") + (be ? "binary_big_endian" : "binary_little_endian") +
                      " 1.0\nelement vertex 4\nproperty " + t.name + " x\nproperty " + t.name +
                      " y\nproperty list uchar float junk\nproperty " + t.name +
                      " z\nproperty double extra\nelement face 1\nproperty list uint8 int32 vertex_indices\n"
                      "end_header\n";
      for (int i = 1; i <= 4; ++i) {
        put_typed(f, t.name, i, be);
        put_typed(f, t.name, i + 1, be);
        put<std::uint8_t>(f, static_cast<std::uint8_t>(i - 1), be);  // list of i-1 floats
        for (int k = 0; k < i - 1; ++k) put<float>(f, 99.0f, be);
        put_typed(f, t.name, i + 2, be);
        put<double>(f, i * 0.5, be);
      }
      put<std::uint8_t>(f, 3, be);
      for (int k = 0; k < 3; ++k) put<std::int32_t>(f, k, be);
      const PointCloud c = read(f, io::Format::Ply);
      ASSERT_EQ(c.size(), 4);
      for (int i = 1; i <= 4; ++i) {
        EXPECT_FLOAT_EQ(c.point(i - 1).x(), static_cast<float>(expected_typed(t.name, i)));
        EXPECT_FLOAT_EQ(c.point(i - 1).y(), static_cast<float>(expected_typed(t.name, i + 1)));
        EXPECT_FLOAT_EQ(c.point(i - 1).z(), static_cast<float>(expected_typed(t.name, i + 2)));
        EXPECT_FLOAT_EQ(c.descriptor("extra")(0, i - 1), static_cast<float>(i * 0.5));
      }
      EXPECT_FALSE(c.has("junk"));
    }
  }
}

TEST(IoPly, AsciiListInsideVertexIsSkipped) {
  const std::string f =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty list uchar int idx\n"
      "property float y\nproperty float z\nproperty float scalar_intensity\nend_header\n"
      "1 2 7 7 2 3 4\n5 0 6 7 8\n";
  const PointCloud c = read(f, io::Format::Ply);
  ASSERT_EQ(c.size(), 2);
  EXPECT_FLOAT_EQ(c.point(0).y(), 2.0f);
  EXPECT_FLOAT_EQ(c.point(1).z(), 7.0f);
  EXPECT_FLOAT_EQ(c.descriptor("intensity")(0, 1), 8.0f);
}

TEST(IoPly, VertexElementAfterFaces) {
  std::string f =
      "ply\nformat binary_little_endian 1.0\nelement face 2\nproperty list uchar uint vertex_indices\n"
      "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (int k = 0; k < 2; ++k) {
    put<std::uint8_t>(f, 2);
    put<std::uint32_t>(f, 0);
    put<std::uint32_t>(f, 0);
  }
  for (float v : {1.0f, 2.0f, 3.0f}) put(f, v);
  const PointCloud c = read(f, io::Format::Ply);
  ASSERT_EQ(c.size(), 1);
  EXPECT_FLOAT_EQ(c.point(0).z(), 3.0f);
}

// ---------------- PCD ----------------

namespace {
// One small cloud in the three PCD encodings: x y z (F4), normal_x/y/z (F4), intensity (U1), ring (U2),
// t (U4, ns), hist (F8 COUNT 3), a "_" padding field, rgb (packed F4).
struct PcdSample {
  static constexpr int n = 5;
  float xyz[n][3] = {{1, 2, 3}, {0, 0, 0}, {-1.5f, 4.25f, 1e-3f}, {7, 8, 9}, {NAN, 1, 1}};
  float nrm[n][3] = {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}, {0.6f, 0.8f, 0}, {0, 0, 1}};
  std::uint8_t inten[n] = {10, 20, 30, 40, 50};
  std::uint16_t ring[n] = {0, 1, 15, 31, 2};
  std::uint32_t t_ns[n] = {0, 25000, 50000000, 99000000, 1};
  double hist[n][3] = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}, {10, 11, 12}, {0.5, 0.25, 0.125}};
  std::uint32_t rgb[n] = {0xff0000, 0x00ff00, 0x0000ff, 0x102030, 0};

  std::string header(const char* mode) const {
    return std::string("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n") +
           "FIELDS x y z normal_x normal_y normal_z intensity ring t hist _ rgb\n"
           "SIZE 4 4 4 4 4 4 1 2 4 8 1 4\nTYPE F F F F F F U U U F U F\nCOUNT 1 1 1 1 1 1 1 1 1 3 2 1\n"
           "WIDTH 5\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 5\nDATA " + mode + "\n";
  }
  // Raw bytes of field f for point i.
  std::string field_bytes(int f, int i) const {
    std::string o;
    float rgbf;
    std::memcpy(&rgbf, &rgb[i], 4);
    switch (f) {
      case 0: case 1: case 2: put(o, xyz[i][f]); break;
      case 3: case 4: case 5: put(o, nrm[i][f - 3]); break;
      case 6: put(o, inten[i]); break;
      case 7: put(o, ring[i]); break;
      case 8: put(o, t_ns[i]); break;
      case 9: for (double h : hist[i]) put(o, h); break;
      case 10: o += "\xAA\xBB"; break;
      case 11: put(o, rgbf); break;
    }
    return o;
  }
  std::string binary() const {
    std::string o = header("binary");
    for (int i = 0; i < n; ++i)
      for (int f = 0; f < 12; ++f) o += field_bytes(f, i);
    return o;
  }
  std::string compressed() const {
    std::string soa;
    for (int f = 0; f < 12; ++f)
      for (int i = 0; i < n; ++i) soa += field_bytes(f, i);
    const std::string z = lzf_compress(soa);
    std::string o = header("binary_compressed");
    put(o, static_cast<std::uint32_t>(z.size()));
    put(o, static_cast<std::uint32_t>(soa.size()));
    return o + z;
  }
  std::string ascii() const {
    std::string o = header("ascii");
    char buf[512];
    for (int i = 0; i < n; ++i) {
      float rgbf;
      std::memcpy(&rgbf, &rgb[i], 4);
      std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g %.9g %.9g %.9g %u %u %u %.17g %.17g %.17g 0 0 %.9g\n",
                    xyz[i][0], xyz[i][1], xyz[i][2], nrm[i][0], nrm[i][1], nrm[i][2], inten[i], ring[i], t_ns[i],
                    hist[i][0], hist[i][1], hist[i][2], rgbf);
      o += buf;
    }
    return o;
  }
};

void check_pcd_sample(const PointCloud& c, const io::ReadStats& st) {
  const PcdSample s;
  EXPECT_EQ(st.points_in_file, 5);
  EXPECT_EQ(st.dropped_zero, 1);
  EXPECT_EQ(st.dropped_non_finite, 1);
  ASSERT_EQ(c.size(), 3);
  const int kept[3] = {0, 2, 3};
  for (int j = 0; j < 3; ++j) {
    const int i = kept[j];
    SCOPED_TRACE("point " + std::to_string(i));
    for (int a = 0; a < 3; ++a) EXPECT_FLOAT_EQ(c.point(j)(a), s.xyz[i][a]);
    for (int a = 0; a < 3; ++a) EXPECT_FLOAT_EQ(c.descriptor("normals")(a, j), s.nrm[i][a]);
    EXPECT_FLOAT_EQ(c.descriptor("intensity")(0, j), s.inten[i]);
    EXPECT_FLOAT_EQ(c.descriptor("ring")(0, j), s.ring[i]);
    EXPECT_FLOAT_EQ(c.descriptor("time")(0, j), static_cast<float>(s.t_ns[i] * 1e-9));
    for (int a = 0; a < 3; ++a) EXPECT_FLOAT_EQ(c.descriptor("hist")(a, j), static_cast<float>(s.hist[i][a]));
    EXPECT_FLOAT_EQ(c.descriptor("color")(0, j), static_cast<float>((s.rgb[i] >> 16) & 255));
    EXPECT_FLOAT_EQ(c.descriptor("color")(1, j), static_cast<float>((s.rgb[i] >> 8) & 255));
    EXPECT_FLOAT_EQ(c.descriptor("color")(2, j), static_cast<float>(s.rgb[i] & 255));
  }
  EXPECT_TRUE(c.find("normals")->is_direction);
  EXPECT_EQ(c.descriptor("hist").rows(), 3);
  EXPECT_EQ(c.descriptors().size(), 6u);  // normals intensity ring time hist color ("_" dropped)
}
}  // namespace

TEST(IoPcd, AsciiBinaryAndCompressedAgree) {
  const PcdSample s;
  io::ReadStats st;
  check_pcd_sample(read(s.ascii(), io::Format::Pcd, &st), st);
  check_pcd_sample(read(s.binary(), io::Format::Pcd, &st), st);
  const std::string z = s.compressed();
  check_pcd_sample(read(z, io::Format::Pcd, &st), st);
  // Auto-detection from content.
  check_pcd_sample(read(z, io::Format::Auto, &st), st);
}

TEST(IoPcd, CompressedLargeRepetitiveCloud) {
  // Long runs (back-references of the maximum length, overlapping copies).
  const int n = 2000;
  std::string soa;
  for (int f = 0; f < 3; ++f)
    for (int i = 0; i < n; ++i) put(soa, static_cast<float>(f + 1) + static_cast<float>(i / 500));
  const std::string zc = lzf_compress(soa);
  ASSERT_LT(zc.size(), soa.size() / 10);
  std::string o = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2000\nHEIGHT 1\nPOINTS 2000\nDATA binary_compressed\n";
  put(o, static_cast<std::uint32_t>(zc.size()));
  put(o, static_cast<std::uint32_t>(soa.size()));
  o += zc;
  const PointCloud c = read(o, io::Format::Pcd);
  ASSERT_EQ(c.size(), n);
  for (int i = 0; i < n; i += 97) {
    EXPECT_FLOAT_EQ(c.point(i).x(), 1.0f + static_cast<float>(i / 500));
    EXPECT_FLOAT_EQ(c.point(i).z(), 3.0f + static_cast<float>(i / 500));
  }
}

TEST(IoPcd, AbsoluteTimestampsBecomeStampPlusOffsets) {
  const double t0 = 1690309709.2853056;
  std::string o = "VERSION 0.7\nFIELDS x y z timestamp\nSIZE 4 4 4 8\nTYPE F F F F\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n";
  for (int i = 0; i < 3; ++i) {
    for (float v : {1.0f, 2.0f, static_cast<float>(i + 1)}) put(o, v);
    put(o, t0 + 0.05 * i);
  }
  const PointCloud c = read(o, io::Format::Pcd);
  EXPECT_DOUBLE_EQ(c.stamp, t0);
  ASSERT_TRUE(c.has("time"));
  EXPECT_FLOAT_EQ(c.descriptor("time")(0, 0), 0.0f);
  EXPECT_NEAR(c.descriptor("time")(0, 2), 0.1f, 1e-6f);

  // Absolute nanoseconds in a "seconds" field (Livox style) are recognised by magnitude.
  std::string ns = "VERSION 0.7\nFIELDS x y z time\nSIZE 4 4 4 8\nTYPE F F F U\nWIDTH 2\nPOINTS 2\nDATA ascii\n"
                   "1 1 1 1690309709285305600\n1 1 2 1690309709385305600\n";
  const PointCloud d = read(ns, io::Format::Pcd);
  EXPECT_NEAR(d.stamp, 1690309709.2853056, 1e-6);
  EXPECT_NEAR(d.descriptor("time")(0, 1), 0.1f, 1e-6f);

  // A sensor's uptime clock (an hour: 3600.000 … 3600.100 s) is absolute too: in float its resolution would be
  // 0.24 ms, and deskewing refuses that (before, only values beyond 10^6 s were recognised).
  std::string up = "VERSION 0.7\nFIELDS x y z timestamp\nSIZE 4 4 4 8\nTYPE F F F F\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n";
  for (int i = 0; i < 3; ++i) {
    for (float v : {1.0f, 2.0f, static_cast<float>(i + 1)}) put(up, v);
    put(up, 3600.0 + 0.05 * i);
  }
  const PointCloud u = read(up, io::Format::Pcd);
  EXPECT_DOUBLE_EQ(u.stamp, 3600.0);
  EXPECT_NEAR(u.descriptor("time")(0, 1), 0.05f, 1e-7f);
  EXPECT_NEAR(u.descriptor("time")(0, 2), 0.10f, 1e-7f);
}

TEST(IoPcd, OrganizedCloudWithNaNs) {
  std::string o = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nDATA ascii\n"
                  "nan nan nan\n1 2 3\n4 5 6\nnan nan nan\n";
  io::ReadStats st;
  const PointCloud c = read(o, io::Format::Pcd, &st);
  EXPECT_EQ(st.points_in_file, 4);
  EXPECT_EQ(st.dropped_non_finite, 2);
  EXPECT_EQ(c.size(), 2);
  EXPECT_EQ(read(o, io::Format::Pcd, &st, true).size(), 4);
}

// ---------------- VTK ----------------

TEST(IoVtk, AttributesNormalsVectorsFieldDataAndCellData) {
  const std::string f =
      "# vtk DataFile Version 3.0\nsynthetic\nASCII\nDATASET POLYDATA\n"
      "POINTS 3 double\n1 2 3 4 5 6\n7 8 9\n"
      "VERTICES 3 6\n1 0\n1 1\n1 2\n"
      "POINT_DATA 3\n"
      "SCALARS intensity float\nLOOKUP_TABLE default\n10 20 30\n"
      "SCALARS rgb_like float 3\nLOOKUP_TABLE default\n1 1 1 2 2 2 3 3 3\n"
      "SCALARS t float\n0\n5e7\n9.9e7\n"  // LOOKUP_TABLE omitted, t in ns
      "NORMALS normals float\n0 0 1 0 1 0 1 0 0\n"
      "VECTORS observationDirections float\n-1 -2 -3 -4 -5 -6 -7 -8 -9\n"
      "VECTORS velocity float\n0.1 0 0 0.2 0 0 0.3 0 0\n"
      "FIELD FieldData 2\nweight 1 3 float\n0.5 0.25 0.125\nlabel 2 3 int\n1 2 3 4 5 6\n"
      "CELL_DATA 3\nSCALARS cellid int 1\nLOOKUP_TABLE default\n0 1 2\n";
  const PointCloud c = read(f, io::Format::Vtk);
  ASSERT_EQ(c.size(), 3);
  EXPECT_FLOAT_EQ(c.point(2).z(), 9.0f);
  EXPECT_FLOAT_EQ(c.descriptor("intensity")(0, 1), 20.0f);
  EXPECT_EQ(c.descriptor("rgb_like").rows(), 3);
  EXPECT_FLOAT_EQ(c.descriptor("rgb_like")(2, 1), 2.0f);
  EXPECT_FLOAT_EQ(c.descriptor("time")(0, 1), 0.05f);
  EXPECT_TRUE(c.find("normals")->is_direction);
  EXPECT_FLOAT_EQ(c.descriptor("normals")(2, 0), 1.0f);
  EXPECT_TRUE(c.find("observation_direction")->is_direction);
  EXPECT_FLOAT_EQ(c.descriptor("observation_direction")(1, 2), -8.0f);
  EXPECT_FALSE(c.find("velocity")->is_direction);
  EXPECT_FLOAT_EQ(c.descriptor("weight")(0, 2), 0.125f);
  EXPECT_FLOAT_EQ(c.descriptor("label")(1, 2), 6.0f);
  EXPECT_FALSE(c.has("cellid"));
}

// ---------------- CSV ----------------

TEST(IoCsv, HeaderNamesAndSeparators) {
  const std::string f =
      "# exported\nx;y;z;normal_x;normal_y;normal_z;intensity;range\n"
      "1;2;3;0;0;1;5;3.7\n\n4 ; 5 ; 6 ; 1 ; 0 ; 0 ; 6 ; 8.8\n";
  const PointCloud c = read(f, io::Format::Csv);
  ASSERT_EQ(c.size(), 2);
  EXPECT_FLOAT_EQ(c.point(1).y(), 5.0f);
  EXPECT_TRUE(c.has("normals"));
  EXPECT_FLOAT_EQ(c.descriptor("intensity")(0, 1), 6.0f);
  EXPECT_FLOAT_EQ(c.descriptor("range")(0, 0), 3.7f);

  // Quoted names, reordered columns.
  const PointCloud q = read("\"z\",\"y\",\"x\"\n3,2,1\n", io::Format::Csv);
  EXPECT_FLOAT_EQ(q.point(0).x(), 1.0f);
  EXPECT_FLOAT_EQ(q.point(0).z(), 3.0f);
}

TEST(IoCsv, HeaderlessColumnCounts) {
  const PointCloud two = read("1 2\n3 4\n", io::Format::Csv);
  EXPECT_FLOAT_EQ(two.point(1).y(), 4.0f);
  EXPECT_FLOAT_EQ(two.point(1).z(), 0.0f);
  const PointCloud six = read("1,2,3,0,0,1\n", io::Format::Csv);
  EXPECT_TRUE(six.has("normals"));
  const PointCloud five = read("1\t2\t3\t4\t5\n", io::Format::Csv);
  EXPECT_FLOAT_EQ(five.descriptor("col3")(0, 0), 4.0f);
  EXPECT_FLOAT_EQ(five.descriptor("col4")(0, 0), 5.0f);
}

// ---------------- KITTI ----------------

TEST(IoKitti, RecordsAndReflectance) {
  std::string f;
  const float recs[4][4] = {{1, 2, 3, 0.5f}, {0, 0, 0, 0}, {-4, 5.5f, -0.25f, 1}, {INFINITY, 0, 0, 0}};
  for (const auto& r : recs)
    for (float v : r) put(f, v);
  test::TempDir dir;
  test::spit(dir / "000000.bin", f);
  io::ReadStats st;
  const PointCloud c = io::read_cloud(dir / "000000.bin", {}, &st);
  EXPECT_EQ(st.points_in_file, 4);
  EXPECT_EQ(st.dropped_zero, 1);
  EXPECT_EQ(st.dropped_non_finite, 1);
  ASSERT_EQ(c.size(), 2);
  EXPECT_FLOAT_EQ(c.point(1).y(), 5.5f);
  EXPECT_FLOAT_EQ(c.descriptor("intensity")(0, 0), 0.5f);
  EXPECT_FLOAT_EQ(c.descriptor("intensity")(0, 1), 1.0f);
}

// ---------------- policy and dispatch ----------------

TEST(IoPolicy, InvalidPointsDroppedCountedOrKept) {
  const std::string f = "x y z v\n1 1 1 1\nnan 0 0 2\n0 0 0 3\n0 inf 0 4\n0 0 1e-30 5\n-0 0 0 6\n";
  io::ReadStats st;
  const PointCloud c = read(f, io::Format::Csv, &st);
  EXPECT_EQ(st.points_in_file, 6);
  EXPECT_EQ(st.dropped_non_finite, 2);
  EXPECT_EQ(st.dropped_zero, 2);  // -0 == 0 exactly; 1e-30 is a real point
  ASSERT_EQ(c.size(), 2);
  EXPECT_FLOAT_EQ(c.descriptor("v")(0, 1), 5.0f);  // descriptors stay aligned with their points
  const PointCloud all = read(f, io::Format::Csv, &st, true);
  EXPECT_EQ(all.size(), 6);
  EXPECT_EQ(st.dropped(), 0);
  EXPECT_FLOAT_EQ(all.descriptor("v")(0, 5), 6.0f);
}

TEST(IoDispatch, FormatFromExtensionAndContent) {
  EXPECT_EQ(io::format_of("a/b.PLY"), io::Format::Ply);
  EXPECT_EQ(io::format_of("b.pcd"), io::Format::Pcd);
  EXPECT_EQ(io::format_of("b.vtk"), io::Format::Vtk);
  EXPECT_EQ(io::format_of("b.csv"), io::Format::Csv);
  EXPECT_EQ(io::format_of("b.txt"), io::Format::Csv);
  EXPECT_EQ(io::format_of("0001.bin"), io::Format::KittiBin);
  test::expect_file_error([] { io::format_of("scan.las"); });
  test::expect_file_error([] { io::read_cloud("/nonexistent/dir/scan.ply"); });
  test::TempDir dir;
  test::expect_file_error([&] { io::read_cloud(dir.path / "."); });  // unknown extension
  std::filesystem::create_directory(dir / "d.ply");
  test::expect_file_error([&] { io::read_cloud(dir / "d.ply"); });  // a directory
  // Buffers: content first, then the name's extension.
  EXPECT_EQ(io::read_cloud_buffer("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                  "property float z\nend_header\n1 2 3\n",
                                  io::Format::Auto, "noext")
                .size(),
            1);
  EXPECT_EQ(io::read_cloud_buffer("1 2 3\n", io::Format::Auto, "x.csv").size(), 1);
  test::expect_file_error([] { io::read_cloud_buffer("1 2 3\n", io::Format::Auto, "noext"); });
}

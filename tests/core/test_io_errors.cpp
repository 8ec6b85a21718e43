// Every error path with a broken file: each must throw wiln::FileError naming the file and the place
// (line or byte offset), never crash, never return a short cloud. Includes random truncations of the real
// files (a fresh seed each run).
#include <gtest/gtest.h>

#include "test_io_helpers.hpp"
#include "test_support.hpp"
#include "wiln/core/io/io.hpp"

using namespace wiln;
using test::put;

namespace {

// Reads and expects a FileError whose message contains every fragment.
void expect_error(const std::string& bytes, io::Format f, std::initializer_list<const char*> fragments) {
  const std::string msg = test::expect_file_error([&] { io::read_cloud_buffer(bytes, f, "broken.file"); });
  EXPECT_EQ(msg.rfind("broken.file: ", 0), 0u) << msg;
  for (const char* frag : fragments) EXPECT_NE(msg.find(frag), std::string::npos) << "'" << frag << "' not in: " << msg;
}

const char* kPlyHead = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n";

std::string binary_ply(int promised, int written) {
  std::string f = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(promised) +
                  "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (int i = 0; i < written * 3; ++i) put(f, 1.0f + static_cast<float>(i));
  return f;
}

}  // namespace

TEST(IoErrors, EmptyFileEveryFormat) {
  for (auto f : {io::Format::Ply, io::Format::Pcd, io::Format::Vtk, io::Format::Csv, io::Format::KittiBin})
    expect_error("", f, {"empty file"});
  expect_error("\n\n  \n", io::Format::Csv, {"no data rows"});
}

TEST(IoErrors, Ply) {
  expect_error(binary_ply(10, 9), io::Format::Ply, {"byte offset", "promises 10 points"});
  // Last vertex cut mid-record: the reader reaches it and names where the body ends.
  std::string cut = binary_ply(3, 3);
  cut.resize(cut.size() - 2);
  expect_error(cut, io::Format::Ply, {"byte offset 115", "promises 3 points"});
  expect_error(binary_ply(2, 3), io::Format::Ply, {"byte offset", "trailing data"});
  expect_error(std::string(kPlyHead) + "1 2 3\n", io::Format::Ply, {"line 9", "unexpected end of file"});
  expect_error(std::string(kPlyHead) + "1 2 3\n4 five 6\n", io::Format::Ply, {"line 9", "bad number 'five'"});
  expect_error(std::string(kPlyHead) + "1 2 3\n4 5\n", io::Format::Ply, {"line 9", "ends before property 'z'"});
  expect_error(std::string(kPlyHead) + "1 2 3\n4 5 6 7\n", io::Format::Ply, {"line 9", "extra values"});
  expect_error(std::string(kPlyHead) + "1 2 3\n4 5 6\ngarbage\n", io::Format::Ply, {"line 10", "trailing data"});
  expect_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n", io::Format::Ply,
               {"line 4", "unknown PLY type 'float128'"});
  expect_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
               io::Format::Ply, {"no z field"});
  expect_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", io::Format::Ply, {"no end_header"});
  expect_error("ply\nformat binary_middle_endian 1.0\n", io::Format::Ply, {"line 2", "unknown PLY format"});
  expect_error("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int v\nend_header\n3 0 1 2\n",
               io::Format::Ply, {"no 'vertex' element"});
  expect_error("PLY\n", io::Format::Ply, {"line 1", "not a PLY file"});
  expect_error("ply\nformat ascii 1.0\nelement vertex -3\n", io::Format::Ply, {"line 3"});
  // Absurd counts are rejected before anything is allocated.
  expect_error("ply\nformat binary_little_endian 1.0\nelement vertex 999999999999\nproperty float x\nproperty float y\n"
               "property float z\nend_header\n0123456789",
               io::Format::Ply, {"byte offset 126", "promises 999999999999 points"});
  expect_error("ply\nformat ascii 1.0\nelement vertex 999999999999\nproperty float x\nproperty float y\n"
               "property float z\nend_header\n1 2 3\n",
               io::Format::Ply, {"promises 999999999999 points"});
  // A list in the vertex element whose length runs past the body.
  std::string l = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                  "property float z\nproperty list uint int junk\nend_header\n";
  for (int i = 0; i < 3; ++i) put(l, 1.0f);
  put<std::uint32_t>(l, 4000000000u);
  expect_error(l, io::Format::Ply, {"byte offset", "truncated body in list 'junk'"});
  // A truncated face element after the vertices is still a truncated file.
  std::string faces = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 5\nproperty list uchar int v\nend_header\n";
  for (int i = 0; i < 3; ++i) put(faces, 1.0f);
  put<std::uint8_t>(faces, 3);
  expect_error(faces, io::Format::Ply, {"byte offset"});
}

TEST(IoErrors, Vtk) {
  const std::string h = "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n";
  expect_error(h + "POINTS 3 float\n1 2 3 4 5 6\n", io::Format::Vtk, {"unexpected end of file"});
  expect_error(h + "POINTS 2 float\n1 2 3 4 x 6\n", io::Format::Vtk, {"line 6", "bad number 'x'"});
  expect_error(h + "POINTS 999999999999 float\n1 2 3\n", io::Format::Vtk, {"line 5", "promises 999999999999"});
  expect_error(h + "POINTS 1 float\n1 2 3\nPOINT_DATA 2\n", io::Format::Vtk, {"line 7", "does not match POINTS 1"});
  expect_error(h + "POINTS 1 float\n1 2 3\nGARBAGE\n", io::Format::Vtk, {"line 7", "unknown VTK keyword 'GARBAGE'"});
  expect_error(h + "POINTS 1 float\n1 2 3 4\n", io::Format::Vtk, {"line 6", "unknown VTK keyword '4'"});
  expect_error(h + "POINTS 1 quad\n1 2 3\n", io::Format::Vtk, {"line 5", "unknown VTK type 'quad'"});
  expect_error(h + "POINTS 1 float\n1 2 3\nPOINT_DATA 1\nSCALARS i float\nLOOKUP_TABLE default\n", io::Format::Vtk,
               {"unexpected end of file"});
  expect_error("# vtk DataFile Version 3.0\nt\nBINARY\n", io::Format::Vtk, {"line 3", "binary"});
  expect_error(h, io::Format::Vtk, {"no POINTS"});
  expect_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\n", io::Format::Vtk, {"unsupported dataset"});
  expect_error(h + "POINTS 1 float\n1 2 3\nSCALARS i float\n1\n", io::Format::Vtk, {"outside POINT_DATA"});
}

TEST(IoErrors, Csv) {
  expect_error("x,y,z\n1,2,3\n4,5\n", io::Format::Csv, {"line 3", "row has 2 fields, expected 3"});
  expect_error("1 2 3\n4 5 6 7\n", io::Format::Csv, {"line 2", "row has 4 fields"});
  expect_error("x,y,z\n1,2,3\n4,,6\n", io::Format::Csv, {"line 3", "empty field"});
  expect_error("x,y,z\n1,2,3\n4,5,6e\n", io::Format::Csv, {"line 3", "bad number '6e'", "column 3"});
  expect_error("a,b,c\n1,2,3\n", io::Format::Csv, {"no x, y, z field"});
  expect_error("x,y,z\n1,2,3\ntrailing garbage line\n", io::Format::Csv, {"line 3"});
  expect_error("7\n8\n", io::Format::Csv, {"line 1", "single column"});
}

TEST(IoErrors, Kitti) {
  std::string f;
  for (int i = 0; i < 8; ++i) put(f, 1.0f);
  f += "abc";
  expect_error(f, io::Format::KittiBin, {"byte offset 32", "3 trailing bytes"});
}

TEST(IoErrors, Pcd) {
  const std::string h = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  std::string bin = h + "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n";
  for (int i = 0; i < 8; ++i) put(bin, 1.0f);
  expect_error(bin, io::Format::Pcd, {"byte offset 97", "promises 3 points"});
  expect_error(h + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n", io::Format::Pcd, {"unexpected end of file"});
  expect_error(h + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n1 2 3\n9 9 9\n", io::Format::Pcd,
               {"line 12", "trailing data"});
  expect_error(h + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 nope\n", io::Format::Pcd,
               {"line 10", "bad number 'nope'", "field 'z'"});
  expect_error(h + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n", io::Format::Pcd, {"line 10", "expected 3"});
  expect_error(h + "WIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n", io::Format::Pcd, {"line 8", "differs from WIDTH"});
  expect_error(h + "WIDTH 999999999999\nHEIGHT 1\nDATA binary\n0123", io::Format::Pcd, {"promises 999999999999"});
  expect_error("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n", io::Format::Pcd,
               {"line 2", "unknown type F3"});
  expect_error("VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n", io::Format::Pcd, {"no z"});
  expect_error("VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n", io::Format::Pcd,
               {"SIZE lists 2 entries"});
  expect_error(h + "WIDTH 1\nDATA lzma\n", io::Format::Pcd, {"line 7", "unknown DATA mode"});
  expect_error(h + "WIDTH 1\n", io::Format::Pcd, {"no DATA line"});
  expect_error(h + "BOGUS 1\n", io::Format::Pcd, {"line 6", "unknown PCD header line"});
  // binary_compressed: sizes inconsistent with the header, corrupt streams, impossible ratios.
  const std::string zh = h + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary_compressed\n";
  auto z = [&](std::uint32_t cs, std::uint32_t us, const std::string& payload) {
    std::string o = zh;
    put(o, cs);
    put(o, us);
    return o + payload;
  };
  expect_error(zh + "abc", io::Format::Pcd, {"no size words"});
  expect_error(z(100, 24, "xx"), io::Format::Pcd, {"compressed size 100 exceeds"});
  expect_error(z(2, 20, "xx"), io::Format::Pcd, {"uncompressed size 20 does not match"});
  // A back-reference before the start of the output.
  expect_error(z(2, 24, std::string("\x20\x05", 2)), io::Format::Pcd, {"corrupt LZF"});
  // A literal run longer than the input.
  expect_error(z(2, 24, std::string("\x1f\x01", 2)), io::Format::Pcd, {"corrupt LZF"});
  // Decodes to fewer bytes than promised.
  expect_error(z(3, 24, std::string("\x01\x01\x02", 3)), io::Format::Pcd, {"corrupt LZF"});
  // 10^9 points promised in a tiny file must not allocate 12 GB.
  std::string big = h + "WIDTH 1000000000\nHEIGHT 1\nPOINTS 1000000000\nDATA binary_compressed\n";
  put<std::uint32_t>(big, 4);
  put<std::uint32_t>(big, 3000000000u);
  expect_error(big + "abcd", io::Format::Pcd, {"uncompressed size"});
}

// Real files cut at random offsets: a FileError, or (only when the cut falls inside the very last number of
// a text file, which still parses) the full point count. Never a crash, never a short cloud.
TEST(IoErrors, TruncatedRealFilesAtRandomOffsets) {
  WILN_SEEDED_RNG();
  const char* files[] = {"small_gicp/source.ply", "libpointmatcher/cloud.00001.vtk",
                         "norlab_icp_mapper/scans/cloud_1690309709_385259008.vtk"};
  for (const char* rel : files) {
    SCOPED_TRACE(rel);
    WILN_REQUIRE_DATA(rel);
    const std::string full = test::slurp(data_path_);
    const io::Format fmt = io::format_of(data_path_);
    io::ReadStats ref;
    io::read_cloud_buffer(full, fmt, rel, {}, &ref);
    std::uniform_int_distribution<std::size_t> cut(0, full.size() - 1);
    int threw = 0;
    const int trials = 25;
    for (int k = 0; k < trials; ++k) {
      // Half the cuts anywhere, half within the last 64 bytes (the hardest place to notice).
      const std::size_t at = k % 2 ? cut(rng) : full.size() - 1 - cut(rng) % std::min<std::size_t>(64, full.size());
      SCOPED_TRACE("cut at " + std::to_string(at));
      const std::string part = full.substr(0, at);
      try {
        io::ReadStats st;
        io::read_cloud_buffer(part, fmt, rel, {}, &st);
        EXPECT_EQ(st.points_in_file, ref.points_in_file) << "silently short cloud";
      } catch (const FileError& e) {
        ++threw;
        EXPECT_NE(std::string(e.what()).find(rel), std::string::npos);
      }
    }
    if (fmt == io::Format::Ply) {
      EXPECT_EQ(threw, trials);  // binary: any missing byte is detected
    }
  }
}

// The same on the text formats without a count (CSV): a cut is either an error or a prefix of the rows.
TEST(IoErrors, TruncatedCsvIsErrorOrPrefix) {
  WILN_SEEDED_RNG();
  WILN_REQUIRE_DATA("libpointmatcher/car_cloud400.csv");
  const std::string full = test::slurp(data_path_);
  std::uniform_int_distribution<std::size_t> cut(1, full.size() - 1);
  for (int k = 0; k < 10; ++k) {
    const std::string part = full.substr(0, cut(rng));
    try {
      io::ReadStats st;
      io::read_cloud_buffer(part, io::Format::Csv, "car", {}, &st);
      EXPECT_LE(st.points_in_file, 24989);
    } catch (const FileError&) {
    }
  }
}

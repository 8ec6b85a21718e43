#pragma once
// Helpers shared by the test_io_*.cpp files: a per-test temporary folder, raw file I/O, little/big-endian
// byte builders for synthetic binary files, and a cloud equality check.
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <unistd.h>

#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"

namespace wiln::test {

// A fresh folder under the system temp dir, removed at scope exit.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    std::string t = (std::filesystem::temp_directory_path() / "wiln_io_XXXXXX").string();
    if (!::mkdtemp(t.data())) throw std::runtime_error("mkdtemp failed");
    path = t;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::filesystem::path operator/(const std::string& leaf) const { return path / leaf; }
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}
inline void spit(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Appends v in the given byte order.
template <class T>
void put(std::string& out, T v, bool big_endian = false) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big))
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

// Expects a FileError (not any other exception); returns its message.
template <class F>
std::string expect_file_error(F&& f) {
  try {
    f();
  } catch (const wiln::FileError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected wiln::FileError, got another exception: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "expected wiln::FileError, nothing was thrown";
  return {};
}

inline void expect_same_cloud(const wiln::PointCloud& a, const wiln::PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_TRUE(a.points() == b.points());
  ASSERT_EQ(a.descriptors().size(), b.descriptors().size());
  for (const auto& d : a.descriptors()) {
    const auto* o = b.find(d.name);
    ASSERT_NE(o, nullptr) << "descriptor " << d.name << " lost";
    EXPECT_EQ(o->dim(), d.dim()) << d.name;
    EXPECT_EQ(o->is_direction, d.is_direction) << d.name;
    if (o->dim() == d.dim()) {
      EXPECT_TRUE(o->data == d.data) << "descriptor " << d.name << " differs";
    }
  }
}

}  // namespace wiln::test

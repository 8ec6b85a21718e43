#include "test_support.hpp"

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>

namespace wiln::test {

std::filesystem::path source_dir() {
  if (const char* s = std::getenv("WILN_SOURCE_DIR")) return s;
  return WILN_SOURCE_DIR_DEFAULT;
}

int for_each_corpus_file(const std::filesystem::path& dir,
                         const std::function<void(const std::filesystem::path& file,
                                                  const std::vector<std::uint8_t>& bytes)>& replay) {
  if (!std::filesystem::is_directory(dir)) {
    ADD_FAILURE() << "missing corpus folder " << dir;
    return 0;
  }
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    SCOPED_TRACE(e.path().string());
    std::ifstream in(e.path(), std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_LE(bytes.size(), 16384u) << "corpus files are meant to stay small";
    replay(e.path(), bytes);
    ++files;
  }
  return files;
}

std::filesystem::path data_dir() {
  if (const char* d = std::getenv("WILN_DATA_DIR")) return d;
  return source_dir().parent_path() / "shared" / "data";
}

std::vector<StampedOdometryPose> read_odometry_csv(const std::filesystem::path& csv) {
  std::vector<StampedOdometryPose> out;
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);  // header
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    std::string cell;
    for (int i = 0; i < 11 && std::getline(ss, cell, ','); ++i) c.push_back(cell);
    if (c.size() < 11) continue;
    StampedOdometryPose p;
    p.sec = c[0];
    p.nanosec = c[1];
    p.pose.translation() = Eigen::Vector3d(std::stod(c[4]), std::stod(c[5]), std::stod(c[6]));
    p.pose.linear() = Eigen::Quaterniond(std::stod(c[10]), std::stod(c[7]), std::stod(c[8]), std::stod(c[9]))
                          .normalized()
                          .toRotationMatrix();
    out.push_back(p);
  }
  return out;
}

std::uint64_t fresh_seed() {
  if (const char* s = std::getenv("WILN_TEST_SEED")) return std::strtoull(s, nullptr, 10);
  std::random_device rd;
  const std::uint64_t seed = (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^
                             static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  ::testing::Test::RecordProperty("seed", std::to_string(seed));
  return seed;
}

}  // namespace wiln::test

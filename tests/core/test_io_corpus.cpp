// Replays every file of the fuzz seed corpus (fuzz/corpus/<format>/, including the regression inputs the
// fuzzers found) through read_cloud_buffer: each must read or throw wiln::Error, nothing else. Keeps the
// corpus meaningful in CI, where the fuzzers themselves do not run.
#include <gtest/gtest.h>

#include <map>

#include "test_io_helpers.hpp"
#include "test_support.hpp"
#include "wiln/core/io/io.hpp"

using namespace wiln;

TEST(IoCorpus, EveryFuzzSeedReadsOrThrowsWilnError) {
  const auto root = test::source_dir() / "fuzz" / "corpus";
  ASSERT_TRUE(std::filesystem::is_directory(root)) << root;
  const std::map<std::string, io::Format> formats = {{"ply", io::Format::Ply},
                                                     {"pcd", io::Format::Pcd},
                                                     {"vtk", io::Format::Vtk},
                                                     {"csv", io::Format::Csv},
                                                     {"kitti", io::Format::KittiBin}};
  int files = 0, read_ok = 0;
  for (const auto& [dir, fmt] : formats) {
    const int here = test::for_each_corpus_file(root / dir, [&, fmt = fmt](const auto& file, const auto& raw) {
      const std::string bytes(raw.begin(), raw.end());
      for (const bool keep : {false, true}) {
        io::ReadOptions o;
        o.keep_invalid = keep;
        io::ReadStats st;
        try {
          const PointCloud c = io::read_cloud_buffer(bytes, fmt, file.filename().string(), o, &st);
          EXPECT_EQ(st.points_in_file - st.dropped(), c.size());
          for (const auto& d : c.descriptors()) EXPECT_EQ(d.data.cols(), c.size());
          read_ok += keep;
        } catch (const Error&) {
        } catch (const std::exception& x) {
          ADD_FAILURE() << "exception other than wiln::Error: " << x.what();
        }
      }
    });
    EXPECT_GT(here, 0) << "empty corpus folder " << dir;
    files += here;
  }
  EXPECT_GT(read_ok, 10);  // the hand-made seeds are valid files
  RecordProperty("corpus_files", files);
}

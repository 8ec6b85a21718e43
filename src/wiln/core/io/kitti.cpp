// KITTI velodyne .bin: a bare sequence of little-endian float32 (x, y, z, reflectance) records.
// With no header, the only consistency check is the size: a partial record means a truncated or foreign file.
#include "wiln/core/io/detail.hpp"

namespace wiln::io::detail {

PointCloud read_kitti(std::string_view data, const std::string& name, const ReadOptions& opt, ReadStats* stats) {
  if (data.empty()) throw FileError::whole(name, "empty file");
  constexpr std::size_t kRecord = 16;
  if (data.size() % kRecord != 0)
    throw FileError::at_byte(name, data.size() - data.size() % kRecord,
                             "partial record: " + std::to_string(data.size() % kRecord) +
                                 " trailing bytes (the file size must be a multiple of 16: x y z reflectance "
                                 "float32)");
  const auto n = static_cast<PointCloud::Index>(data.size() / kRecord);
  CloudBuilder b(name);
  b.add("x");
  b.add("y");
  b.add("z");
  b.add("intensity");  // KITTI's reflectance, in [0, 1]
  b.allocate(n);
  const auto* p = reinterpret_cast<const unsigned char*>(data.data());
  for (PointCloud::Index i = 0; i < n; ++i)
    for (int c = 0; c < 4; ++c)
      b.set(c, i, load_scalar(p + static_cast<std::size_t>(i) * kRecord + 4 * static_cast<std::size_t>(c), Scalar::F32,
                              false));
  return b.finish(opt, stats);
}

}  // namespace wiln::io::detail

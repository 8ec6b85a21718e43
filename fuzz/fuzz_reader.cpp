// libFuzzer harness for one reader (the format is chosen at compile time, see CMakeLists.txt).
// Contract under test: read_cloud_buffer returns a consistent cloud or throws wiln::Error. Any other
// exception, a crash, a sanitizer report or a broken invariant is a bug. A cloud that reads is also written
// as binary PLY and PCD and read back: positions and descriptors must survive bit for bit.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "harness.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/io/detail.hpp"
#include "wiln/core/io/io.hpp"

namespace {

#if defined(WILN_FUZZ_FORMAT_ply)
constexpr wiln::io::Format kFormat = wiln::io::Format::Ply;
#elif defined(WILN_FUZZ_FORMAT_pcd)
constexpr wiln::io::Format kFormat = wiln::io::Format::Pcd;
#elif defined(WILN_FUZZ_FORMAT_vtk)
constexpr wiln::io::Format kFormat = wiln::io::Format::Vtk;
#elif defined(WILN_FUZZ_FORMAT_csv)
constexpr wiln::io::Format kFormat = wiln::io::Format::Csv;
#elif defined(WILN_FUZZ_FORMAT_kitti)
constexpr wiln::io::Format kFormat = wiln::io::Format::KittiBin;
#else
#error "define WILN_FUZZ_FORMAT_<fmt>"
#endif

using wiln::fuzz::bug;

bool same_float(float a, float b) { return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, 4) == 0; }

void check_consistent(const wiln::PointCloud& c, const wiln::io::ReadStats& st, bool keep) {
  for (const auto& d : c.descriptors())
    if (d.data.cols() != c.size() || d.dim() <= 0) bug("descriptor size differs from the cloud size");
  if (st.points_in_file - st.dropped() != c.size()) bug("stats do not add up");
  if (keep && st.dropped() != 0) bug("keep_invalid dropped points");
  if (!keep && c.count_invalid().total() != 0) bug("invalid point kept");
}

void round_trip(const wiln::PointCloud& c, bool ply) {
  std::string bytes;
  try {
    bytes = ply ? wiln::io::detail::write_ply(c) : wiln::io::detail::write_pcd(c);
  } catch (const wiln::Error&) {
    return;  // a name a header cannot hold: refused up front, which is the writer's documented behaviour
  }
  wiln::io::ReadOptions keep;
  keep.keep_invalid = true;
  const wiln::PointCloud r = wiln::io::read_cloud_buffer(bytes, ply ? wiln::io::Format::Ply : wiln::io::Format::Pcd,
                                                         "roundtrip", keep);
  if (r.size() != c.size()) bug("round trip changed the point count");
  for (Eigen::Index i = 0; i < c.points().size(); ++i)
    if (!same_float(c.points().data()[i], r.points().data()[i])) bug("round trip changed a position");
  if (r.descriptors().size() != c.descriptors().size()) bug("round trip changed the descriptor set");
  for (const auto& d : c.descriptors()) {
    const auto* o = r.find(d.name);
    if (!o || o->dim() != d.dim()) bug("round trip lost or reshaped a descriptor");
    if (d.name == wiln::descriptor::kTime) continue;  // time goes through the absolute/relative heuristics
    for (Eigen::Index i = 0; i < d.data.size(); ++i)
      if (!same_float(d.data.data()[i], o->data.data()[i])) bug("round trip changed a descriptor value");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view buf(reinterpret_cast<const char*>(data), size);
  for (const bool keep : {false, true}) {
    wiln::io::ReadOptions opt;
    opt.keep_invalid = keep;
    wiln::io::ReadStats st;
    wiln::PointCloud c;
    try {
      c = wiln::io::read_cloud_buffer(buf, kFormat, "fuzz", opt, &st);
    } catch (const wiln::Error&) {
      return 0;  // rejected input: the expected outcome for most mutations
    }
    check_consistent(c, st, keep);
    if (keep) {
      round_trip(c, true);
      round_trip(c, false);
    }
  }
  return 0;
}

// sensor_msgs/PointCloud2 layout → wiln::PointCloud (see cloud.hpp). No ROS types here.
#include "wiln/bag/cloud.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "wiln/core/error.hpp"

namespace wiln::bag {
namespace {

enum : std::uint8_t { kInt8 = 1, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool is_integer(std::uint8_t dt) { return dt >= kInt8 && dt <= kUint32; }

template <class T>
T load(const std::uint8_t* p, bool swap) {
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

double load_as_double(const std::uint8_t* p, std::uint8_t dt, bool swap) {
  switch (dt) {
    case kInt8: return load<std::int8_t>(p, false);
    case kUint8: return load<std::uint8_t>(p, false);
    case kInt16: return load<std::int16_t>(p, swap);
    case kUint16: return load<std::uint16_t>(p, swap);
    case kInt32: return load<std::int32_t>(p, swap);
    case kUint32: return load<std::uint32_t>(p, swap);
    case kFloat32: return load<float>(p, swap);
    case kFloat64: return load<double>(p, swap);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

const CloudField* field(const CloudMessage& m, std::initializer_list<const char*> names) {
  for (const char* n : names)
    for (const auto& f : m.fields)
      if (f.name == n) return &f;
  return nullptr;
}

std::string field_list(const CloudMessage& m) {
  std::string s;
  for (const auto& f : m.fields) s += (s.empty() ? "" : ", ") + f.name;
  return s.empty() ? "none" : s;
}

}  // namespace

std::uint32_t datatype_size(std::uint8_t dt) {
  switch (dt) {
    case kInt8: case kUint8: return 1;
    case kInt16: case kUint16: return 2;
    case kInt32: case kUint32: case kFloat32: return 4;
    case kFloat64: return 8;
  }
  return 0;
}

PointCloud convert_cloud(const CloudMessage& m, const CloudOptions& opt, const std::string& where, CloudStats* stats) {
  const bool swap = m.is_bigendian != (std::endian::native == std::endian::big);
  const std::uint64_t n = static_cast<std::uint64_t>(m.width) * m.height;
  // Layout checks, before any byte is read.
  for (const auto& f : m.fields) {
    const std::uint32_t sz = datatype_size(f.datatype);
    if (sz == 0)
      throw Error(where + ": PointCloud2 field '" + f.name + "' has unknown datatype " + std::to_string(f.datatype));
    if (static_cast<std::uint64_t>(f.offset) + static_cast<std::uint64_t>(sz) * std::max<std::uint32_t>(f.count, 1) >
        m.point_step)
      throw Error(where + ": PointCloud2 field '" + f.name + "' (offset " + std::to_string(f.offset) +
                  ") does not fit in point_step " + std::to_string(m.point_step));
  }
  if (n > 0) {
    if (static_cast<std::uint64_t>(m.point_step) * m.width > m.row_step)
      throw Error(where + ": PointCloud2 row_step " + std::to_string(m.row_step) + " < width " +
                  std::to_string(m.width) + " × point_step " + std::to_string(m.point_step));
    if (static_cast<std::uint64_t>(m.row_step) * m.height > m.data_size)
      throw Error(where + ": PointCloud2 data holds " + std::to_string(m.data_size) + " bytes, layout needs " +
                  std::to_string(static_cast<std::uint64_t>(m.row_step) * m.height) + " (height " +
                  std::to_string(m.height) + " × row_step " + std::to_string(m.row_step) + ")");
  }
  const CloudField* fx = field(m, {"x"});
  const CloudField* fy = field(m, {"y"});
  const CloudField* fz = field(m, {"z"});
  if (!fx || !fy || !fz) {
    std::string missing;
    for (auto [f, name] : {std::pair{fx, "x"}, std::pair{fy, "y"}, std::pair{fz, "z"}})
      if (!f) missing += (missing.empty() ? "" : ", ") + std::string(name);
    throw Error(where + ": PointCloud2 without field " + missing + " (fields: " + field_list(m) + ")");
  }
  const CloudField* fi = field(m, {"intensity", "reflectivity"});
  const CloudField* fr = field(m, {"ring", "channel", "laser_id"});
  const CloudField* ft = field(m, {"t", "time", "timestamp", "time_offset", "offset_time"});
  std::vector<std::pair<const CloudField*, std::string>> extra;
  for (const auto& name : opt.extra_fields) {
    const CloudField* f = field(m, {name.c_str()});
    if (!f) throw Error(where + ": PointCloud2 has no field '" + name + "' (fields: " + field_list(m) + ")");
    if (f != fi && f != fr && f != ft && f != fx && f != fy && f != fz) extra.emplace_back(f, name);
  }

  PointCloud cloud(static_cast<PointCloud::Index>(n));
  cloud.stamp = m.stamp;
  cloud.frame = m.frame_id;
  if (fi) cloud.add_descriptor(descriptor::kIntensity, 1);
  if (fr) cloud.add_descriptor(descriptor::kRing, 1);
  for (const auto& e : extra) cloud.add_descriptor(e.second, 1);
  std::vector<double> raw_time;  // per kept point, the field's value (converted after the pass)
  if (ft) raw_time.reserve(n);
  Eigen::MatrixXf* intensity = fi ? &cloud.descriptor(descriptor::kIntensity) : nullptr;
  Eigen::MatrixXf* ring = fr ? &cloud.descriptor(descriptor::kRing) : nullptr;
  std::vector<Eigen::MatrixXf*> extra_data;
  for (const auto& e : extra) extra_data.push_back(&cloud.descriptor(e.second));

  CloudStats st;
  st.points_in_message = static_cast<std::int64_t>(n);
  PointCloud::Index k = 0;
  for (std::uint32_t row = 0; row < m.height; ++row) {
    const std::uint8_t* rp = m.data + static_cast<std::size_t>(row) * m.row_step;
    for (std::uint32_t col = 0; col < m.width; ++col) {
      const std::uint8_t* p = rp + static_cast<std::size_t>(col) * m.point_step;
      // Checked as stored (float): a float64 position beyond float range becomes inf, one below it 0
      // (found by fuzz_cloud_message: a finite double of 1e300 was kept as an infinite point).
      const Eigen::Vector3f q(static_cast<float>(load_as_double(p + fx->offset, fx->datatype, swap)),
                              static_cast<float>(load_as_double(p + fy->offset, fy->datatype, swap)),
                              static_cast<float>(load_as_double(p + fz->offset, fz->datatype, swap)));
      if (!opt.keep_invalid) {
        if (!q.allFinite()) {
          ++st.dropped_non_finite;
          continue;
        }
        if (q.x() == 0 && q.y() == 0 && q.z() == 0) {
          ++st.dropped_zero;
          continue;
        }
      }
      cloud.point(k) = q;
      if (intensity) (*intensity)(0, k) = static_cast<float>(load_as_double(p + fi->offset, fi->datatype, swap));
      if (ring) (*ring)(0, k) = static_cast<float>(load_as_double(p + fr->offset, fr->datatype, swap));
      for (std::size_t e = 0; e < extra.size(); ++e)
        (*extra_data[e])(0, k) =
            static_cast<float>(load_as_double(p + extra[e].first->offset, extra[e].first->datatype, swap));
      if (ft) raw_time.push_back(load_as_double(p + ft->offset, ft->datatype, swap));
      ++k;
    }
  }
  cloud.resize(k);

  if (ft && k > 0) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t i = 0; i < raw_time.size(); ++i) {
      const double v = raw_time[i];
      if (!std::isfinite(v)) {
        std::ostringstream os;
        os << where << ": PointCloud2 time field '" << ft->name << "' is " << v << " at point " << i;
        throw CloudTimeError(os.str());
      }
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    // Which representation: integer → nanoseconds from the stamp; floating → absolute seconds when the values
    // lie around the stamp, else seconds from the stamp.
    double scale = 1, offset = 0;
    if (is_integer(ft->datatype)) {
      scale = 1e-9;
    } else if (m.stamp != 0 && std::abs(lo - m.stamp) <= opt.max_sweep && std::abs(hi - m.stamp) <= opt.max_sweep) {
      offset = -m.stamp;
    }
    const double rlo = (lo + offset) * scale, rhi = (hi + offset) * scale;
    if (std::abs(rlo) > opt.max_sweep || std::abs(rhi) > opt.max_sweep) {
      std::ostringstream os;
      os.precision(17);
      os << where << ": PointCloud2 time field '" << ft->name << "' holds [" << lo << ", " << hi
         << "], neither offsets within ±" << opt.max_sweep << " s of the stamp nor absolute times around the stamp "
         << m.stamp;
      throw CloudTimeError(os.str());
    }
    auto& t = cloud.add_descriptor(descriptor::kTime, 1);
    for (PointCloud::Index i = 0; i < k; ++i)
      t(0, i) = static_cast<float>((raw_time[static_cast<std::size_t>(i)] + offset) * scale);
    st.time_field = ft->name;
  }
  if (stats) *stats = st;
  return cloud;
}

}  // namespace wiln::bag

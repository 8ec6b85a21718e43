// BagReader: rosbag_storage underneath, wiln types out (see reader.hpp).
#include "wiln/bag/reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <set>
#include <sstream>

#include "msgs.hpp"
#include "wiln/ros/convert.hpp"
#include "raw_scan.hpp"
#include "wiln/core/error.hpp"

namespace wiln::bag {
namespace {

using namespace detail;

std::string fmt_time(double t) {
  char b[64];
  std::snprintf(b, sizeof b, "%.9f", t);
  return b;
}

using rosmsg::isometry;  // shared with the nodes (ros/common)

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

std::string topic_list(const BagInfo& info) {
  std::string s;
  for (const auto& t : info.topics) s += (s.empty() ? "" : ", ") + t.name + " (" + t.type + ")";
  return s.empty() ? "none" : s;
}

// Bounds-checked reading of a serialized message. The generated deserializers resize a vector to the length
// the message claims before checking it against the bytes that are there: a corrupt length in a
// PointCloud2's data would make them allocate and zero up to 4 GiB. PointCloud2 and TFMessage (the two
// types with variable-length arrays) are therefore parsed here; the others hold only fixed arrays and
// strings, which ROS checks before allocating.
class Raw {
 public:
  Raw(const std::uint8_t* p, std::size_t n, const std::string& where) : p_(p), end_(p + n), where_(where) {}
  const std::uint8_t* take(std::size_t n) {
    if (static_cast<std::size_t>(end_ - p_) < n)
      throw Error(where_ + ": corrupt message: needs " + std::to_string(n) + " more bytes, " +
                  std::to_string(end_ - p_) + " left");
    const std::uint8_t* q = p_;
    p_ += n;
    return q;
  }
  template <class T>
  T get() {
    T v;
    std::memcpy(&v, take(sizeof(T)), sizeof(T));
    return v;
  }
  std::string str() {
    const auto n = get<std::uint32_t>();
    const std::uint8_t* q = take(n);
    return std::string(reinterpret_cast<const char*>(q), n);
  }
  ros::Time time() {
    ros::Time t;
    t.sec = get<std::uint32_t>();
    t.nsec = get<std::uint32_t>();
    return t;
  }
  std::size_t left() const { return static_cast<std::size_t>(end_ - p_); }

 private:
  const std::uint8_t* p_;
  const std::uint8_t* end_;
  const std::string& where_;
};

std::vector<std::uint8_t> serialized(const rosbag::MessageInstance& m) {
  std::vector<std::uint8_t> buf(m.size());
  ros::serialization::OStream os(buf.data(), static_cast<std::uint32_t>(buf.size()));
  m.write(os);
  return buf;
}

}  // namespace

prior::BodyVelocity to_body_velocity(const OdometrySample& o) {
  prior::BodyVelocity v;
  v.t = o.t;
  v.linear = o.linear;
  v.yaw_rate = o.angular.z();
  return v;
}

bool FixSample::valid() const { return status >= 0 && std::isfinite(latitude) && std::isfinite(longitude); }

double TopicInfo::frequency() const {
  return messages >= 2 && last_time > first_time ? static_cast<double>(messages - 1) / (last_time - first_time) : 0.0;
}

const TopicInfo* BagInfo::find(const std::string& topic) const {
  for (const auto& t : topics)
    if (t.name == topic) return &t;
  return nullptr;
}

struct BagReader::Impl {
  rosbag::Bag bag;
  RawScan scan;
  bool chunks_verified = false;
};

BagReader::BagReader(const std::filesystem::path& path) : impl_(new Impl) {
  const std::string name = path.string();
  try {
    impl_->scan = scan_bag(path);
    const RawScan& scan = impl_->scan;
    info_.path = name;
    info_.size_bytes = scan.size;
    info_.chunks = scan.chunks;
    try {
      impl_->bag.open(name, rosbag::bagmode::Read);
    } catch (const std::exception& e) {
      throw FileError::whole(name, std::string("corrupt bag: ") + e.what());
    }
    info_.version_major = static_cast<int>(impl_->bag.getMajorVersion());
    info_.version_minor = static_cast<int>(impl_->bag.getMinorVersion());
    try {
      rosbag::View all(impl_->bag);
      std::map<std::string, TopicInfo> topics;
      for (const rosbag::ConnectionInfo* c : all.getConnections()) {
        rosbag::View one(impl_->bag, [id = c->id](const rosbag::ConnectionInfo* ci) { return ci->id == id; });
        TopicInfo& t = topics[c->topic];
        if (t.connections > 0 && t.type != c->datatype)
          throw FileError::whole(name, "topic " + c->topic + " has two types, " + t.type + " and " + c->datatype);
        t.name = c->topic;
        t.type = c->datatype;
        t.md5sum = c->md5sum;
        const auto n = static_cast<std::int64_t>(one.size());
        if (n > 0) {
          const double b = seconds(one.getBeginTime()), e = seconds(one.getEndTime());
          t.first_time = t.messages == 0 ? b : std::min(t.first_time, b);
          t.last_time = t.messages == 0 ? e : std::max(t.last_time, e);
        }
        t.messages += n;
        ++t.connections;
      }
      info_.messages = static_cast<std::int64_t>(all.size());
      if (info_.messages > 0) {
        info_.start_time = seconds(all.getBeginTime());
        info_.end_time = seconds(all.getEndTime());
      }
      for (auto& [n, t] : topics) info_.topics.push_back(std::move(t));
    } catch (const FileError&) {
      throw;
    } catch (const std::exception& e) {
      throw FileError::whole(name, std::string("corrupt bag index: ") + e.what());
    }
  } catch (...) {
    delete impl_;
    throw;
  }
}

BagReader::~BagReader() { delete impl_; }

const TopicInfo& BagReader::require(const std::string& topic, const std::string& type) const {
  const TopicInfo* t = info_.find(topic);
  if (!t) throw Error(info_.path + ": no topic '" + topic + "' in the bag; topics: " + topic_list(info_));
  if (!type.empty() && t->type != type)
    throw Error(info_.path + ": topic '" + topic + "' has type " + t->type + ", not " + type);
  return *t;
}

std::map<std::string, TopicStats> BagReader::read(const Subscriptions& subs, const ReadOptions& opt) const {
  // Which topic goes where; every one must exist with its type before anything is read.
  enum Kind { kCloud, kImu, kOdom, kFix, kTf };
  std::map<std::string, Kind> kind;
  auto add = [&](const auto& m, Kind k, const char* type) {
    for (const auto& [topic, cb] : m) {
      if (!cb) continue;
      // tf2_msgs/TFMessage, or the older tf/tfMessage of ROS 1 bags recorded before tf2: the same definition.
      if (!(k == kTf && require(topic).type == "tf/tfMessage")) require(topic, type);
      if (!kind.emplace(topic, k).second) throw Error(info_.path + ": topic '" + topic + "' subscribed twice");
    }
  };
  add(subs.clouds, kCloud, "sensor_msgs/PointCloud2");
  add(subs.imu, kImu, "sensor_msgs/Imu");
  add(subs.odometry, kOdom, "nav_msgs/Odometry");
  add(subs.fixes, kFix, "sensor_msgs/NavSatFix");
  add(subs.transforms, kTf, "tf2_msgs/TFMessage");
  std::map<std::string, TopicStats> stats;
  if (kind.empty()) return stats;
  std::vector<std::string> topics;
  for (const auto& [t, k] : kind) topics.push_back(t), stats[t];

  const std::string& bagname = info_.path;
  if (opt.verify_chunks && !impl_->chunks_verified) {
    verify_chunks(bagname, impl_->scan);
    impl_->chunks_verified = true;
  }
  std::map<std::string, double> last_stamp;
  std::map<std::string, std::int64_t> index;  // per-topic message index (0-based)
  std::int64_t done = 0, total = 0;
  try {
    rosbag::View view(impl_->bag, rosbag::TopicQuery(topics));
    total = static_cast<std::int64_t>(view.size());
    const std::int64_t every = std::max<std::int64_t>(1, total / 100);
    if (opt.progress) opt.progress(0, total);
    for (const rosbag::MessageInstance& m : view) {
      const std::string& topic = m.getTopic();
      const Kind k = kind.at(topic);
      const std::int64_t i = index[topic]++;
      TopicStats& ts = stats[topic];
      const std::string where = bagname + ": " + topic + " message " + std::to_string(i);
      const double record_time = seconds(m.getTime());
      // Stamp policy: header stamp (or record time), strictly increasing per topic except on tf topics.
      auto stamp_ok = [&](const ros::Time& header_stamp) -> std::optional<double> {
        double t = record_time;
        if (opt.stamps == StampSource::Header) {
          if (header_stamp.isZero() && k != kTf)
            throw Error(where + ": header.stamp is zero (unset by the driver?); read with record times instead "
                                "(StampSource::Record, `--record-time`)");
          t = seconds(header_stamp);
        }
        if (k != kTf) {
          auto it = last_stamp.find(topic);
          if (it != last_stamp.end() && !(t > it->second)) {
            if (opt.out_of_order == OutOfOrder::Drop) {
              ++ts.dropped_out_of_order;
              return std::nullopt;
            }
            throw Error(where + ": stamp " + fmt_time(t) + " is not after the previous one " + fmt_time(it->second) +
                        " (out of order or duplicated); drop such messages with OutOfOrder::Drop "
                        "(`--drop-out-of-order`)");
          }
          last_stamp[topic] = t;
        }
        return t;
      };
      auto wrong = [&]() -> Error {
        return Error(where + ": message definition (md5 " + m.getMD5Sum() + ") is not the " + info_.find(topic)->type +
                     " wiln knows");
      };
      switch (k) {
        case kImu: {
          const auto msg = m.instantiate<Imu>();
          if (!msg) throw wrong();
          const auto t = stamp_ok(msg->header.stamp);
          if (!t) break;
          prior::ImuSample s;
          s.t = *t;
          s.gyro = {msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z};
          s.accel = {msg->linear_acceleration.x, msg->linear_acceleration.y, msg->linear_acceleration.z};
          if (!finite(s.gyro) || !finite(s.accel)) {
            ++ts.dropped_invalid;
            break;
          }
          ++ts.messages;
          subs.imu.at(topic)(s);
          break;
        }
        case kOdom: {
          const auto msg = m.instantiate<Odometry>();
          if (!msg) throw wrong();
          const auto t = stamp_ok(msg->header.stamp);
          if (!t) break;
          OdometrySample o;
          o.t = *t;
          o.frame_id = msg->header.frame_id;
          o.child_frame_id = msg->child_frame_id;
          const auto& p = msg->pose.pose;
          o.pose = isometry(p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y,
                            p.orientation.z, p.orientation.w);
          o.linear = {msg->twist.twist.linear.x, msg->twist.twist.linear.y, msg->twist.twist.linear.z};
          o.angular = {msg->twist.twist.angular.x, msg->twist.twist.angular.y, msg->twist.twist.angular.z};
          if (!finite(o.linear) || !finite(o.angular)) {
            ++ts.dropped_invalid;
            break;
          }
          ++ts.messages;
          subs.odometry.at(topic)(o);
          break;
        }
        case kFix: {
          const auto msg = m.instantiate<NavSatFix>();
          if (!msg) throw wrong();
          const auto t = stamp_ok(msg->header.stamp);
          if (!t) break;
          FixSample f;
          f.t = *t;
          f.frame_id = msg->header.frame_id;
          f.status = msg->status.status;
          f.latitude = msg->latitude;
          f.longitude = msg->longitude;
          f.altitude = msg->altitude;
          for (int j = 0; j < 9; ++j) f.position_covariance[j] = msg->position_covariance[static_cast<std::size_t>(j)];
          f.covariance_type = msg->position_covariance_type;
          if (!f.valid()) ++ts.dropped_invalid;  // kept: the consumer decides (valid() tells)
          ++ts.messages;
          subs.fixes.at(topic)(f);
          break;
        }
        case kTf: {
          if (m.getMD5Sum() != ros::message_traits::MD5Sum<TFMessage>::value()) throw wrong();
          const std::vector<std::uint8_t> buf = serialized(m);
          Raw raw(buf.data(), buf.size(), where);
          const bool is_static = topic.find("tf_static") != std::string::npos;
          const auto n = raw.get<std::uint32_t>();
          if (static_cast<std::uint64_t>(n) * 76 > raw.left())  // 76: the smallest serialized transform
            throw Error(where + ": corrupt message: " + std::to_string(n) + " transforms in " +
                        std::to_string(raw.left()) + " bytes");
          for (std::uint32_t j = 0; j < n; ++j) {
            TransformSample s;
            (void)raw.get<std::uint32_t>();  // seq
            const ros::Time stamp = raw.time();
            s.parent = raw.str();
            s.child = raw.str();
            double v[7];
            std::memcpy(v, raw.take(sizeof v), sizeof v);
            s.t = opt.stamps == StampSource::Header ? seconds(stamp) : record_time;
            s.transform = isometry(v[0], v[1], v[2], v[3], v[4], v[5], v[6]);
            s.is_static = is_static;
            subs.transforms.at(topic)(s);
          }
          ++ts.messages;
          break;
        }
        case kCloud: {
          if (m.getMD5Sum() != ros::message_traits::MD5Sum<PointCloud2>::value()) throw wrong();
          const std::vector<std::uint8_t> buf = serialized(m);
          Raw raw(buf.data(), buf.size(), where);
          CloudMessage cm;
          (void)raw.get<std::uint32_t>();  // seq
          const ros::Time header_stamp = raw.time();
          cm.frame_id = raw.str();
          cm.height = raw.get<std::uint32_t>();
          cm.width = raw.get<std::uint32_t>();
          const auto nf = raw.get<std::uint32_t>();
          if (static_cast<std::uint64_t>(nf) * 13 > raw.left())  // 13: the smallest serialized PointField
            throw Error(where + ": corrupt message: " + std::to_string(nf) + " PointFields in " +
                        std::to_string(raw.left()) + " bytes");
          for (std::uint32_t j = 0; j < nf; ++j) {
            CloudField f;
            f.name = raw.str();
            f.offset = raw.get<std::uint32_t>();
            f.datatype = raw.get<std::uint8_t>();
            f.count = raw.get<std::uint32_t>();
            cm.fields.push_back(std::move(f));
          }
          cm.is_bigendian = raw.get<std::uint8_t>() != 0;
          cm.point_step = raw.get<std::uint32_t>();
          cm.row_step = raw.get<std::uint32_t>();
          cm.data_size = raw.get<std::uint32_t>();
          cm.data = raw.take(cm.data_size);
          const auto t = stamp_ok(header_stamp);
          if (!t) break;
          cm.stamp = *t;
          CloudStats cs;
          PointCloud cloud;
          try {
            cloud = convert_cloud(cm, opt.cloud, where, &cs);
          } catch (const CloudTimeError& e) {  // one bad sweep, not a bad bag: dropped, counted, the first one said
            ++ts.dropped_invalid;
            if (ts.first_invalid.empty()) ts.first_invalid = e.what();
            break;
          }
          ts.points_dropped += cs.dropped_non_finite + cs.dropped_zero;
          ++ts.messages;
          subs.clouds.at(topic)(std::move(cloud));
          break;
        }
      }
      ++done;
      if (opt.progress && (done % every == 0)) opt.progress(done, total);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw FileError::whole(bagname, "corrupt bag: after " + std::to_string(done) + " of " + std::to_string(total) +
                                        " messages: " + e.what());
  }
  if (opt.progress) opt.progress(done, total);
  return stats;
}

BagData BagReader::read_all(const Topics& topics, const ReadOptions& options,
                            std::map<std::string, TopicStats>* stats) const {
  BagData d;
  Subscriptions s;
  if (!topics.cloud.empty()) s.clouds[topics.cloud] = [&](PointCloud&& c) { d.clouds.push_back(std::move(c)); };
  if (!topics.imu.empty()) s.imu[topics.imu] = [&](const prior::ImuSample& x) { d.imu.push_back(x); };
  if (!topics.odometry.empty()) s.odometry[topics.odometry] = [&](const OdometrySample& x) { d.odometry.push_back(x); };
  if (!topics.fix.empty()) s.fixes[topics.fix] = [&](const FixSample& x) { d.fixes.push_back(x); };
  for (const auto& t : topics.tf) s.transforms[t] = [&](const TransformSample& x) { d.transforms.push_back(x); };
  auto st = read(s, options);
  if (stats) *stats = std::move(st);
  return d;
}

BagInfo bag_info(const std::filesystem::path& path) { return BagReader(path).info(); }

std::string format_info(const BagInfo& info) {
  std::ostringstream os;
  char b[256];
  os << "path:        " << info.path << "\n";
  os << "version:     " << info.version_major << "." << info.version_minor << "\n";
  std::snprintf(b, sizeof b, "%.1f", info.duration());
  os << "duration:    " << b << " s\n";
  os << "start:       " << fmt_time(info.start_time) << "\n";
  os << "end:         " << fmt_time(info.end_time) << "\n";
  std::snprintf(b, sizeof b, "%.1f", static_cast<double>(info.size_bytes) / 1024.0);
  os << "size:        " << b << " KiB\n";
  os << "messages:    " << info.messages << "\n";
  std::int64_t chunks = 0;
  for (const auto& [c, n] : info.chunks) chunks += n;
  os << "compression:";
  if (info.chunks.empty()) os << " none";
  for (const auto& [c, n] : info.chunks) os << " " << c << " [" << n << "/" << chunks << " chunks]";
  os << "\n";
  std::size_t w = 0, wt = 0;
  for (const auto& t : info.topics) w = std::max(w, t.name.size()), wt = std::max(wt, t.type.size());
  os << "topics:\n";
  for (const auto& t : info.topics) {
    std::snprintf(b, sizeof b, "  %-*s %8lld msgs %8.2f Hz  %-*s", static_cast<int>(w), t.name.c_str(),
                  static_cast<long long>(t.messages), t.frequency(), static_cast<int>(wt), t.type.c_str());
    os << b;
    if (t.connections > 1) os << " (" << t.connections << " connections)";
    os << "\n";
  }
  return os.str();
}

Eigen::Vector3d enu_of(double lat_deg, double lon_deg, double alt, double lat0_deg, double lon0_deg, double alt0) {
  constexpr double a = 6378137.0, f = 1.0 / 298.257223563, e2 = f * (2 - f);
  constexpr double d2r = 3.14159265358979323846 / 180.0;
  auto ecef = [&](double lat, double lon, double h) {
    const double sl = std::sin(lat * d2r), cl = std::cos(lat * d2r);
    const double N = a / std::sqrt(1 - e2 * sl * sl);
    return Eigen::Vector3d((N + h) * cl * std::cos(lon * d2r), (N + h) * cl * std::sin(lon * d2r),
                           (N * (1 - e2) + h) * sl);
  };
  const Eigen::Vector3d d = ecef(lat_deg, lon_deg, alt) - ecef(lat0_deg, lon0_deg, alt0);
  const double sl = std::sin(lat0_deg * d2r), cl = std::cos(lat0_deg * d2r);
  const double so = std::sin(lon0_deg * d2r), co = std::cos(lon0_deg * d2r);
  return {-so * d.x() + co * d.y(), -sl * co * d.x() - sl * so * d.y() + cl * d.z(),
          cl * co * d.x() + cl * so * d.y() + sl * d.z()};
}

}  // namespace wiln::bag

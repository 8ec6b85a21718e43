#include "wiln/bag/sim_bag.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/core/io/tum.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/prior/sample_csv.hpp"
#include "wiln/sim/run_reader.hpp"

namespace wiln::bag {
namespace {

constexpr double kD2r = 3.14159265358979323846 / 180.0;
constexpr double kA = 6378137.0, kF = 1.0 / 298.257223563, kE2 = kF * (2 - kF);

std::vector<std::vector<std::string>> read_csv_rows(const std::filesystem::path& p, std::size_t columns) {
  std::ifstream in(p);
  if (!in) throw FileError::whole(p.string(), "cannot open");
  std::vector<std::vector<std::string>> rows;
  std::string line;
  std::uint64_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (n == 1 || line.empty()) continue;  // header
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream ls(line);
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    if (cells.size() != columns)
      throw FileError::at_line(p.string(), n, "expected " + std::to_string(columns) + " columns, found " +
                                                   std::to_string(cells.size()));
    rows.push_back(std::move(cells));
  }
  return rows;
}

double number(const std::string& s, const std::filesystem::path& p, std::size_t row) {
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size() || !std::isfinite(v)) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    throw FileError::at_line(p.string(), row + 2, "not a number: '" + s + "'");
  }
}

}  // namespace

Eigen::Vector3d geodetic_of(const Eigen::Vector3d& enu, double lat0, double lon0, double alt0) {
  const double sl = std::sin(lat0 * kD2r), cl = std::cos(lat0 * kD2r);
  const double so = std::sin(lon0 * kD2r), co = std::cos(lon0 * kD2r);
  const double N0 = kA / std::sqrt(1 - kE2 * sl * sl);
  const Eigen::Vector3d origin((N0 + alt0) * cl * co, (N0 + alt0) * cl * so, (N0 * (1 - kE2) + alt0) * sl);
  Eigen::Matrix3d R;  // ECEF ← ENU
  R << -so, -sl * co, cl * co, co, -sl * so, cl * so, 0, cl, sl;
  const Eigen::Vector3d e = origin + R * enu;
  const double lon = std::atan2(e.y(), e.x());
  const double p = std::hypot(e.x(), e.y());
  double lat = std::atan2(e.z(), p * (1 - kE2)), h = 0;
  for (int i = 0; i < 8; ++i) {  // converges to < 1e-12 rad in 3–4 iterations at any altitude on Earth
    const double s = std::sin(lat);
    const double N = kA / std::sqrt(1 - kE2 * s * s);
    h = p / std::cos(lat) - N;
    lat = std::atan2(e.z(), p * (1 - kE2 * N / (N + h)));
  }
  return {lat / kD2r, lon / kD2r, h};
}

TrackOdometry::TrackOdometry(double track_width) : track_width_(track_width) {
  if (!(track_width > 0)) throw Error("track odometry: the track width must be positive");
}

const Isometry3& TrackOdometry::add(double t, double left, double right) {
  v_ = 0.5 * (left + right);
  omega_ = (right - left) / track_width_;
  const double dt = started_ ? t - t_ : 0.0;
  started_ = true;
  t_ = t;
  x_ += v_ * dt * std::cos(yaw_ + 0.5 * omega_ * dt);  // heading at the step's midpoint
  y_ += v_ * dt * std::sin(yaw_ + 0.5 * omega_ * dt);
  yaw_ += omega_ * dt;
  pose_ = from_xyz_rpy(x_, y_, 0, 0, 0, yaw_);
  return pose_;
}

SimBagSummary write_sim_bag(const std::filesystem::path& run, const std::filesystem::path& bag_path,
                            const SimBagOptions& opt) {
  const sim::RunManifest m = sim::read_run_manifest(run);
  const Isometry3 T_base_lidar = m.base_lidar, T_base_imu = m.base_imu;
  const double track_width = m.track_width;

  const auto imu = prior::read_imu_csv(run / "imu.csv");
  const auto wheels = prior::read_wheels_csv(run / "wheels.csv");
  const auto truth = io::read_tum(run / "ground_truth.tum");
  const auto sweeps = sim::read_sweep_index(run / "sweeps.csv");
  const auto gnss = read_csv_rows(run / "gnss.csv", 6);
  const double total = static_cast<double>(imu.size() + wheels.wheels.size() + truth.size() + sweeps.size() + gnss.size());
  double done = 0;
  auto tick = [&](double n = 1) {
    done += n;
    if (opt.progress && (static_cast<std::int64_t>(done) % 500 == 0)) opt.progress(done / std::max(total, 1.0));
  };

  SimBagSummary s;
  BagWriter w(bag_path, opt.compression);
  const double e = opt.epoch;
  double t_first = truth.empty() ? 0 : truth.front().t;
  if (!imu.empty()) t_first = std::min(t_first, imu.front().t);

  // tf_static first: consumers look the extrinsics up before the first scan.
  std::vector<TransformSample> tfs;
  tfs.push_back({t_first + e, "base_link", "lidar", T_base_lidar, true});
  tfs.push_back({t_first + e, "base_link", "imu", T_base_imu, true});
  w.write_transforms("/tf_static", tfs, t_first + e);

  for (auto sample : imu) {
    sample.t += e;
    w.write_imu("/imu/data", sample, "imu");
    ++s.imu, tick();
  }

  // Wheel odometry as a diff-drive controller publishes it: planar dead reckoning of the track speeds.
  TrackOdometry dead_reckoning(track_width);
  for (const auto& wh : wheels.wheels) {
    const Isometry3& pose = dead_reckoning.add(wh.t, wh.left, wh.right);
    OdometrySample o;
    o.t = wh.t + e;
    o.frame_id = "odom";
    o.child_frame_id = "base_link";
    o.pose = pose;
    o.linear = {dead_reckoning.v(), 0, 0};
    o.angular = {0, 0, dead_reckoning.omega()};
    w.write_odometry("/wheel_odom", o);
    ++s.wheel_odom, tick();
  }

  for (std::size_t i = 0; i < truth.size(); ++i) {
    OdometrySample o;
    o.t = truth[i].t + e;
    o.frame_id = "world";
    o.child_frame_id = "base_link";
    o.pose = truth[i].pose;
    if (truth.size() >= 2) {
      const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 == truth.size() ? i : i + 1;
      const double dt = truth[b].t - truth[a].t;
      const Isometry3 d = truth[a].pose.inverse() * truth[b].pose;  // in base_link at a
      const Eigen::AngleAxisd aa(d.linear());
      const Eigen::Matrix3d R_i_a = truth[i].pose.linear().transpose() * truth[a].pose.linear();
      o.linear = R_i_a * d.translation() / dt;
      o.angular = R_i_a * (aa.axis() * aa.angle()) / dt;
    }
    w.write_odometry("/ground_truth/odom", o);
    ++s.ground_truth, tick();
  }

  for (std::size_t i = 0; i < gnss.size(); ++i) {
    const auto p = run / "gnss.csv";
    const Eigen::Vector3d enu(number(gnss[i][1], p, i), number(gnss[i][2], p, i), number(gnss[i][3], p, i));
    const double sigma = number(gnss[i][4], p, i);
    const Eigen::Vector3d g = geodetic_of(enu, opt.origin_latitude, opt.origin_longitude, opt.origin_altitude);
    FixSample f;
    f.t = number(gnss[i][0], p, i) + e;
    f.frame_id = "gnss";
    f.status = 0;
    f.latitude = g.x();
    f.longitude = g.y();
    f.altitude = g.z();
    f.position_covariance[0] = f.position_covariance[4] = f.position_covariance[8] = sigma * sigma;
    f.covariance_type = 2;  // COVARIANCE_TYPE_DIAGONAL_KNOWN
    w.write_fix("/gnss/fix", f);
    ++s.fixes, tick();
  }

  for (const auto& sweep : sweeps) {
    tick();
    if (sweep.file.empty()) continue;  // indexed but not written (--sweep-stride)
    PointCloud c = io::read_cloud(run / sweep.file);
    c.stamp = sweep.stamp + e;
    c.frame = "lidar";
    w.write_cloud("/lidar/points", c);
    ++s.clouds;
  }
  s.messages = w.messages();
  s.start = t_first + e;
  s.end = std::max({truth.empty() ? 0 : truth.back().t, imu.empty() ? 0 : imu.back().t}) + e;
  w.close();
  if (opt.progress) opt.progress(1.0);
  return s;
}

}  // namespace wiln::bag

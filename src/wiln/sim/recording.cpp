#include "wiln/sim/recording.hpp"

#include <iomanip>
#include <sstream>

#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/sim/world_io.hpp"

namespace wiln::sim {

std::string tum_line(double t, const Isometry3& T) {
  const Eigen::Quaterniond q(T.linear());
  std::ostringstream o;
  o << std::fixed << std::setprecision(6) << t << ' ' << T.translation().x() << ' ' << T.translation().y() << ' '
    << T.translation().z() << ' ' << std::setprecision(9) << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w()
    << '\n';
  return o.str();
}

namespace {
std::ofstream open(const std::filesystem::path& p, const char* header) {
  std::ofstream f(p);
  if (!f) throw FileError::whole(p.string(), "cannot create");
  f << std::setprecision(9);
  if (header) f << header << '\n';
  return f;
}
}  // namespace

RunRecorder::RunRecorder(const std::filesystem::path& dir, bool write_sweeps, int sweep_stride)
    : dir_(dir), write_sweeps_(write_sweeps), stride_(sweep_stride < 1 ? 1 : sweep_stride) {
  if (std::filesystem::exists(dir) && !std::filesystem::is_empty(dir))
    throw Error("sim: output folder " + dir.string() + " exists and is not empty");
  std::filesystem::create_directories(dir / "sweeps");
  sweeps_csv_ = open(dir / "sweeps.csv", "index,stamp,file,points");
  lidar_tum_ = open(dir / "lidar_poses.tum", "# stamp x y z qx qy qz qw (world <- lidar at sweep start)");
  truth_tum_ = open(dir / "ground_truth.tum", "# t x y z qx qy qz qw (world <- base_link)");
  imu_csv_ = open(dir / "imu.csv", "t,wx,wy,wz,ax,ay,az");
  wheels_csv_ = open(dir / "wheels.csv", "t,v_left,v_right");
  gnss_csv_ = open(dir / "gnss.csv", "t,x,y,z,sigma,satellites");
  events_csv_ = open(dir / "events.csv", "t,kind,detail");
}

void RunRecorder::write(const StepOutput& out) {
  for (size_t k = 0; k < out.sweeps.size(); ++k) {
    const PointCloud& c = out.sweeps[k];
    std::ostringstream name;
    name << "sweeps/" << std::setw(6) << std::setfill('0') << n_sweeps_ << ".ply";
    const bool written = write_sweeps_ && n_sweeps_ % stride_ == 0;
    if (written) io::write_cloud(dir_ / name.str(), c);
    sweeps_csv_ << n_sweeps_ << ',' << std::fixed << std::setprecision(6) << c.stamp << ','
                << (written ? name.str() : "") << ',' << c.size() << '\n';
    lidar_tum_ << tum_line(c.stamp, out.sweep_poses[k]);
    ++n_sweeps_;
    n_points_ += c.size();
  }
  for (const auto& g : out.truth) truth_tum_ << tum_line(g.t, g.pose), ++n_truth_;
  for (const auto& s : out.imu) {
    imu_csv_ << std::fixed << std::setprecision(4) << s.t << std::setprecision(7);
    for (int k = 0; k < 3; ++k) imu_csv_ << ',' << s.gyro[k];
    for (int k = 0; k < 3; ++k) imu_csv_ << ',' << s.accel[k];
    imu_csv_ << '\n';
    ++n_imu_;
  }
  for (const auto& w : out.wheels)
    wheels_csv_ << std::fixed << std::setprecision(4) << w.t << std::setprecision(6) << ',' << w.left << ',' << w.right << '\n', ++n_wheels_;
  for (const auto& g : out.gnss)
    gnss_csv_ << std::fixed << std::setprecision(3) << g.t << ',' << g.position.x() << ',' << g.position.y() << ','
              << g.position.z() << ',' << g.sigma << ',' << g.satellites << '\n', ++n_gnss_;
  for (size_t k = 0; k < out.sweep_movers.size() && k < out.sweeps.size(); ++k)
    for (size_t id = 0; id < out.sweep_movers[k].size(); ++id) {
      if (!movers_csv_.is_open()) movers_csv_ = open(dir_ / "movers.csv", "stamp,id,kind,x,y,z,yaw,length,width,height");
      const MoverBox& b = out.sweep_movers[k][id];
      movers_csv_ << std::fixed << std::setprecision(6) << out.sweeps[k].stamp << ',' << id << ',' << b.kind
                  << std::setprecision(3) << ',' << b.base.x() << ',' << b.base.y() << ',' << b.base.z() << ','
                  << std::setprecision(4) << b.yaw << std::setprecision(3) << ',' << 2 * b.half_length << ','
                  << 2 * b.half_width << ',' << b.height << '\n';
      ++n_movers_;
    }
  for (const auto& e : out.events)
    events_csv_ << std::fixed << std::setprecision(3) << e.t << ',' << e.kind << ",\"" << e.detail << "\"\n", ++n_events_;
}

void RunRecorder::finish(const Simulator& sim, const std::map<std::string, std::string>& meta) {
  for (auto* f : {&sweeps_csv_, &lidar_tum_, &truth_tum_, &imu_csv_, &wheels_csv_, &gnss_csv_, &events_csv_}) {
    f->flush();
    if (!*f) throw FileError::whole(dir_.string(), "write failed (disk full?)");
  }
  if (movers_csv_.is_open() && !movers_csv_.flush()) throw FileError::whole(dir_.string(), "write failed (disk full?)");
  std::ostringstream m;
  m << std::setprecision(10);
  m << "# A wiln simulator run (docs/sim.md, \"Recording format\").\n";
  m << "format: wiln-sim-run\nversion: " << kRunFormatVersion << "\n";
  m << "world:\n  seed: " << sim.world().seed << "\n  hash: \"" << hex64(sim.world().hash()) << "\"\n  days_after: "
    << sim.world().days_after << "\n";
  m << "run:\n";
  for (const auto& [k, v] : meta) m << "  " << k << ": \"" << v << "\"\n";
  m << "  duration: " << sim.time() << "\n  collisions: " << sim.collisions() << "\n";
  m << "frames:\n  world: \"x east, y north, z up, metres; origin at the garage\"\n"
    << "  base_link: \"footprint centre at ground level, x forward, y left, z up (REP 103)\"\n"
    << "  lidar_extrinsic: \"" << sim.config().lidar.extrinsic << "\"  # base_link -> lidar, x y z roll pitch yaw\n"
    << "  imu_extrinsic: \"" << sim.config().imu.extrinsic << "\"  # base_link -> imu\n"
    << "  gnss_antenna: [" << sim.config().gnss.antenna[0] << ", " << sim.config().gnss.antenna[1] << ", "
    << sim.config().gnss.antenna[2] << "]  # base_link, m: gnss.csv holds fixes of this point\n";
  m << "files:\n"
    << "  sweeps: {pattern: \"sweeps/NNNNNN.ply\", count: " << n_sweeps_ << ", written_every: " << stride_
    << ", written: " << (write_sweeps_ ? "true" : "false") << ", points: " << n_points_
    << ", fields: [x, y, z, time, ring, intensity], frame: lidar, note: \"points in the lidar frame at their own firing time; time = s since the stamp in sweeps.csv\"}\n"
    << "  sweeps_index: {file: sweeps.csv, columns: [index, stamp, file, points]}\n"
    << "  lidar_poses: {file: lidar_poses.tum, columns: [stamp, x, y, z, qx, qy, qz, qw], rows: " << n_sweeps_ << "}\n"
    << "  ground_truth: {file: ground_truth.tum, columns: [t, x, y, z, qx, qy, qz, qw], rows: " << n_truth_ << "}\n"
    << "  imu: {file: imu.csv, rate_hz: " << sim.config().imu.rate_hz << ", rows: " << n_imu_ << "}\n"
    << "  wheels: {file: wheels.csv, rate_hz: " << sim.config().wheels.rate_hz << ", rows: " << n_wheels_
    << ", track_width: " << sim.config().vehicle.track_width << "}\n"
    << "  gnss: {file: gnss.csv, rate_hz: " << sim.config().gnss.rate_hz << ", rows: " << n_gnss_ << "}\n"
    << "  events: {file: events.csv, rows: " << n_events_ << "}\n";
  if (n_movers_ > 0)
    m << "  movers: {file: movers.csv, columns: [stamp, id, kind, x, y, z, yaw, length, width, height], rows: " << n_movers_
      << ", note: \"ground-truth boxes of people and cars at each sweep stamp; z = bottom, world frame\"}\n";
  m << "config:\n";
  std::istringstream cfg(to_yaml(sim.config()));
  for (std::string line; std::getline(cfg, line);) m << "  " << line << '\n';
  std::ofstream f(dir_ / "manifest.yaml");
  f << m.str();
  if (!f) throw FileError::whole((dir_ / "manifest.yaml").string(), "cannot write");
}

}  // namespace wiln::sim

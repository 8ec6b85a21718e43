// `wiln map build`: a map from any source's scans and poses (issue 4; docs/mapping.md "Offline building").
//
// Scans are the point-cloud files of one folder (any format io::read_cloud reads), matched to the poses of a
// TUM file either by the time in their names (`cloud_<sec>_<nsec>.<ext>`, as norlab_icp_mapper writes them:
// the pose is interpolated at that time, SE(3) slerp/lerp) or, when no name carries a time, one pose per file
// natural name order (digit runs compared as numbers: scan_2 before scan_10). Poses are T_map_robot; the configuration's lidar extrinsic (prior.extrinsics.
// robot_to_lidar, identity by default, so sensor poses work as they are) gives T_map_sensor. Scans with
// per-point times can be deskewed with the same trajectory (--deskew). With --register each scan is refined by
// ICP against the local map first (mapping::build_map_offline). The poses as inserted are stored with the map
// as trajectory "scans".
#include <algorithm>
#include <cctype>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "map_commands.hpp"
#include "progress.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/core/io/tum.hpp"
#include "wiln/mapping/offline.hpp"
#include "wiln/prior/deskew.hpp"
#include "wiln/prior/trajectory_buffer.hpp"
#include "wiln/registration/icp.hpp"
#include "wiln/store/map_database.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

namespace {

struct BuildArgs {
  std::string scans, poses, db, name, config, report, sensor;
  bool register_scans = false, deskew = false, keep_going = false, replace = false, quiet = false;
  double max_gap = 0.5;       // s: interpolation between poses further apart than this is refused
  double max_offset = 0.01;   // s: a scan this close to the first/last pose takes that pose
};

struct ScanFile {
  std::filesystem::path path;
  std::optional<double> stamp;  // from the name
  std::int64_t sec = 0, nsec = 0;
};

// `<prefix>_<sec>_<nsec>.<ext>` (norlab_icp_mapper: cloud_1690309709_285305600.vtk): <nsec> is an integer
// count of nanoseconds (ROS stamps; not necessarily zero-padded), kept exact as integers for sorting.
std::optional<ScanFile> parse_stamp(const std::filesystem::path& p) {
  static const std::regex re(R"(^(.*_)?(\d{1,12})_(\d{1,9})$)");
  const std::string stem = p.stem().string();
  std::smatch m;
  if (!std::regex_match(stem, m, re)) return std::nullopt;
  ScanFile f;
  f.path = p;
  f.sec = std::stoll(m[2].str());
  f.nsec = std::stoll(m[3].str());
  f.stamp = static_cast<double>(f.sec) + 1e-9 * static_cast<double>(f.nsec);
  return f;
}

// Natural order of file names: runs of digits compare as numbers (scan_2 < scan_10, as a person numbering scans
// means them; plain string order would put scan_10 between scan_1 and scan_2 and pair it with the wrong pose).
// Equal numbers with different zero padding, and everything else, fall back to plain string order.
bool natural_less(const std::string& a, const std::string& b) {
  const auto digit = [](char c) { return c >= '0' && c <= '9'; };
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (digit(a[i]) && digit(b[j])) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && digit(a[ie])) ++ie;
      while (je < b.size() && digit(b[je])) ++je;
      std::size_t is = i, js = j;  // skip leading zeros, then the longer run is the larger number
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  if (a.size() - i != b.size() - j) return a.size() - i < b.size() - j;
  return a < b;
}

std::vector<ScanFile> list_scans(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw wiln::Error("map build: --scans " + dir.string() + " is not a folder");
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (!(ext == ".ply" || ext == ".pcd" || ext == ".vtk" || ext == ".csv" || ext == ".txt" || ext == ".bin")) continue;
    // A scan that cannot be read (a dangling link, a folder named like a scan) is an error, not a scan left out.
    std::error_code fe;
    if (!std::filesystem::is_regular_file(e.path(), fe))
      throw wiln::Error("map build: " + e.path().string() + " is not a readable file (" +
                        (fe ? fe.message() : std::string("a dangling link, or not a regular file")) + ")");
    files.push_back(e.path());
  }
  if (ec) throw wiln::Error("map build: cannot list " + dir.string() + ": " + ec.message());
  if (files.empty())
    throw wiln::Error("map build: no point-cloud file (.ply .pcd .vtk .csv .txt .bin) in " + dir.string());
  std::sort(files.begin(), files.end(), [](const std::filesystem::path& x, const std::filesystem::path& y) {
    return natural_less(x.filename().string(), y.filename().string());
  });
  std::vector<ScanFile> out;
  std::size_t stamped = 0;
  for (const auto& f : files) {
    auto s = parse_stamp(f);
    if (s) ++stamped;
    out.push_back(s ? *s : ScanFile{f, std::nullopt});
  }
  if (stamped != 0 && stamped != out.size()) {
    const auto it = std::find_if(out.begin(), out.end(), [](const ScanFile& s) { return !s.stamp; });
    throw wiln::Error("map build: " + std::to_string(stamped) + " of " + std::to_string(out.size()) +
                      " scan names carry a time (cloud_<sec>_<nsec>) but " + it->path.filename().string() +
                      " does not: name every scan that way, or none (then poses match in natural name order)");
  }
  if (stamped != 0) {
    std::sort(out.begin(), out.end(),
              [](const ScanFile& a, const ScanFile& b) { return a.sec != b.sec ? a.sec < b.sec : a.nsec < b.nsec; });
    for (std::size_t i = 1; i < out.size(); ++i)
      if (out[i].sec == out[i - 1].sec && out[i].nsec == out[i - 1].nsec)
        throw wiln::Error("map build: " + out[i - 1].path.filename().string() + " and " +
                          out[i].path.filename().string() + " have the same time");
  }
  return out;
}

std::string seconds_text(double t) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

// The pose of the robot at a scan's time, from the TUM poses (throws naming the scan when not covered).
class PoseLookup {
 public:
  PoseLookup(const std::vector<wiln::io::StampedTransform>& poses, double max_gap, double max_offset)
      : max_offset_(max_offset) {
    wiln::prior::TrajectoryOptions o;
    o.extrapolation = wiln::prior::Extrapolation::None;
    o.max_gap = max_gap;
    traj_ = wiln::prior::TrajectoryBuffer(o);
    for (const auto& p : poses) traj_.push(p.t, p.pose);
    first_ = poses.front();
    last_ = poses.back();
  }
  wiln::Isometry3 at(double t, const std::string& scan) const {
    if (t < first_.t && first_.t - t <= max_offset_) return first_.pose;
    if (t > last_.t && t - last_.t <= max_offset_) return last_.pose;
    if (!traj_.covers(t)) {
      try {
        (void)traj_.at(t);
      } catch (const wiln::Error& e) {
        throw wiln::Error("map build: no pose for scan " + scan + " (t = " + seconds_text(t) + " s): " + e.what());
      }
    }
    return traj_.at(t);
  }
  const wiln::prior::TrajectoryBuffer& trajectory() const { return traj_; }

 private:
  wiln::prior::TrajectoryBuffer traj_;
  wiln::io::StampedTransform first_, last_;
  double max_offset_;
};

std::string csv_report(const std::vector<ScanFile>& files, const std::vector<double>& times,
                       const wiln::mapping::OfflineResult& r) {
  std::ostringstream o;
  o << "index,file,t,registered,skipped,stop_reason,iterations,residual,overlap,correction_m,correction_rad,"
       "inserted,removed,registration_ms,update_ms\n";
  char buf[512];
  for (const auto& s : r.scans) {
    const wiln::Isometry3 d = s.pose_in.inverse() * s.pose_out;
    const double rot = Eigen::AngleAxisd(d.rotation()).angle();
    std::snprintf(buf, sizeof buf, "%zu,%s,%.9f,%d,%d,%s,%d,%.6g,%.6g,%.6g,%.6g,%" PRId64 ",%" PRId64 ",%.3f,%.3f\n",
                  s.index, files[s.index].path.filename().string().c_str(), times[s.index], s.registered ? 1 : 0,
                  s.skipped ? 1 : 0, s.stop_reason.c_str(), s.iterations, s.residual, s.overlap,
                  d.translation().norm(), rot, s.inserted, s.removed, s.registration_ms, s.update_ms);
    o << buf;
  }
  return o.str();
}

// After a failed build: what the database holds now, read back from it (the failure may have come before the
// first scan, while completing the map, or in the final swap of a replacement).
std::string what_was_kept(const std::string& db_file, const std::string& name, const std::string& building) {
  try {
    if (!std::filesystem::exists(db_file)) return " (nothing was written)";
    const wiln::store::MapDatabase db(db_file, wiln::store::MapDatabase::Access::ReadOnly);
    const auto state = [&](const std::string& map) {
      const auto info = db.info(map);
      const auto c = info.metadata.extra.find("complete");
      return std::to_string(info.points) + " points, metadata complete: " +
             (c == info.metadata.extra.end() ? std::string("not set") : c->second);
    };
    if (building != name) {  // a replacement
      std::string s = " (map '" + name + "' is " + (db.has_map(name) ? "unchanged" : "gone") + "; ";
      return s + (db.has_map(building) ? "what was built is in map '" + building + "': " + state(building) + ")"
                                       : "nothing of the replacement was kept)");
    }
    return db.has_map(name) ? " (map '" + name + "' now holds " + state(name) + ")" : " (no map '" + name + "' was created)";
  } catch (const wiln::Error& e) {
    return std::string(" (the database cannot be read back to say what was kept: ") + e.what() + ")";
  }
}

int run_build(const BuildArgs& a) {
  using namespace wiln;
  const teach_repeat::PipelineConfig pipeline = teach_repeat::load_pipeline_config(a.config);
  const std::vector<ScanFile> files = list_scans(a.scans);
  const std::vector<io::StampedTransform> poses = io::read_tum(a.poses);
  const bool by_name = files.front().stamp.has_value();
  if (!by_name && files.size() != poses.size())
    throw Error("map build: the scan names carry no time (cloud_<sec>_<nsec>), so scans match poses in natural "
                "name order (scan_2 before scan_10), but " + a.scans + " has " + std::to_string(files.size()) + " scans and " + a.poses +
                " has " + std::to_string(poses.size()) + " poses");
  if (!(a.max_gap > 0) || !(a.max_offset >= 0))  // (NaN fails both; inf means no bound)
    throw Error("map build: --max-gap must be > 0 and --max-offset ≥ 0");
  const PoseLookup lookup(poses, a.max_gap, a.max_offset);
  const Isometry3 T_robot_lidar = pipeline.localizer.prior.robot_to_lidar;
  prior::DeskewOptions deskew_options = pipeline.localizer.prior.deskew;
  deskew_options.enabled = true;
  prior::Deskewer deskewer(deskew_options, T_robot_lidar);

  // Every scan's time: from its name, else its pose's.
  std::vector<double> times(files.size());
  for (std::size_t i = 0; i < files.size(); ++i) times[i] = by_name ? *files[i].stamp : poses[i].t;
  // Check every match before reading a single cloud: a bad pair is found in seconds, not after an hour. With
  // --deskew a scan needs poses over its whole sweep, which only its points' times tell: the first and the last
  // scans (where a trajectory that stops at a scan's stamp runs short) are read and deskewed once here, the others
  // are checked at their stamps.
  const std::size_t last = files.size() - 1;
  if (by_name)
    for (std::size_t i = 0; i < files.size(); ++i)
      if (!a.deskew || (i != 0 && i != last)) (void)lookup.at(times[i], files[i].path.filename().string());

  mapping::OfflineOptions o;
  o.mapping = pipeline.mapping;
  o.store = pipeline.store;
  o.register_scans = a.register_scans;
  o.icp = pipeline.localizer.icp;
  o.stop_on_failure = !a.keep_going;
  cli::ProgressBar bar(a.quiet);
  std::size_t next = 0;
  std::int64_t dropped = 0, deskewed = 0;
  o.progress = [&](std::size_t done) {
    bar.update(static_cast<double>(done) / static_cast<double>(files.size()),
               std::to_string(done) + "/" + std::to_string(files.size()) + " scans");
  };
  // Scan i read, deskewed and posed; `t` = the time of the pose it is in (deskewed: the reference time).
  struct Loaded {
    mapping::OfflineScan scan;
    double t = 0;
    std::int64_t dropped = 0;
    bool deskewed = false;
  };
  const auto load = [&](std::size_t i) {
    const std::string name = files[i].path.filename().string();
    io::ReadStats rs;
    Loaded l;
    l.scan.cloud = io::read_cloud(files[i].path, {}, &rs);
    l.dropped = rs.dropped();
    if (l.scan.cloud.empty()) throw Error("map build: scan " + name + " has no valid point");
    l.scan.cloud.stamp = times[i];
    l.t = times[i];
    if (a.deskew) {
      try {
        const prior::DeskewReport d = deskewer.apply(l.scan.cloud, lookup.trajectory());
        if (d.deskewed) {
          l.deskewed = true;
          l.t = d.reference_time;
        }
      } catch (const Error& e) {
        throw Error("map build: cannot deskew scan " + name + ": " + e.what());
      }
    }
    l.scan.T_map_sensor = (by_name || a.deskew ? lookup.at(l.t, name) : poses[i].pose) * T_robot_lidar;
    return l;
  };
  if (a.deskew) {
    (void)load(0);
    if (last != 0) (void)load(last);
  }
  const mapping::ScanSource source = [&]() -> std::optional<mapping::OfflineScan> {
    if (next == files.size()) return std::nullopt;
    const std::size_t i = next++;
    Loaded l = load(i);
    dropped += l.dropped;
    deskewed += l.deskewed;
    times[i] = l.t;  // the time of the pose the scan is in: its trajectory's and report's
    return std::move(l.scan);
  };

  store::MapMetadata meta;
  meta.cell_size = pipeline.mapping.cell_size;
  meta.sensor = a.sensor;
  meta.config_yaml = pipeline.yaml;
  meta.extra = {{"source", "wiln map build"},
                {"scans", std::filesystem::absolute(a.scans).string()},
                {"poses", std::filesystem::absolute(a.poses).string()},
                {"registered", a.register_scans ? "true" : "false"},
                {"deskewed", a.deskew ? "true" : "false"},
                {"complete", "false"}};  // until every scan is in (as an interrupted teach says)
  // A replacement is built under a staging name and replaces the old map only when complete (offline.hpp).
  const std::string building =
      a.replace && std::filesystem::exists(a.db) && std::filesystem::file_size(a.db) > 0  // (an empty file is new)
          ? store::MapDatabase(a.db, store::MapDatabase::Access::ReadOnly).name_to_build(a.name, true)
          : a.name;
  // The poses as inserted, as the map's "scans" trajectory (robot frame, like a teach's "path"); then the map
  // is complete.
  auto complete = [&](store::MapDatabase& db, const std::string& map, const mapping::OfflineResult& res) {
    ReferenceTrajectory traj;
    for (const auto& s : res.scans) {
      if (s.skipped) continue;
      ReferencePose p;
      p.t = times[s.index];
      p.pose = s.pose_out * T_robot_lidar.inverse();
      traj.push_back(p);
    }
    db.write_trajectory(map, "scans", traj);
    db.set_metadata(map, "complete", "true");
  };
  mapping::OfflineResult r;
  try {
    r = mapping::build_map_offline(source, a.db, a.name, meta, o, a.replace, complete);
  } catch (const Error& e) {
    bar.done();
    throw Error(std::string(e.what()) + what_was_kept(a.db, a.name, building));
  }
  bar.done();
  if (!a.report.empty()) io::write_text_atomic(a.report, csv_report(files, times, r));

  std::size_t registered = 0;
  double max_corr = 0;
  for (const auto& s : r.scans) {
    registered += s.registered;
    max_corr = std::max(max_corr, (s.pose_in.inverse() * s.pose_out).translation().norm());
  }
  std::printf("map '%s' in %s: %zu scans (%s), %zu registered, %zu skipped, %" PRId64 " points in %" PRId64
              " cells, %.1f s\n",
              a.name.c_str(), a.db.c_str(), r.scans.size(), by_name ? "matched by time" : "matched in order",
              registered, r.skipped, r.map_points, r.cells, r.seconds);
  if (a.register_scans) std::printf("  largest registration correction: %.3f m\n", max_corr);
  if (a.deskew) std::printf("  deskewed %" PRId64 " of %zu scans\n", deskewed, r.scans.size());
  if (dropped > 0) std::printf("  dropped %" PRId64 " invalid points (NaN, inf, zero) while reading\n", dropped);
  for (const auto& s : r.scans)
    if (s.skipped)
      std::printf("  skipped %s: registration %s\n", files[s.index].path.filename().string().c_str(),
                  s.stop_reason.c_str());
  return r.skipped > 0 ? 1 : 0;
}

const wiln::cli::MapRegistrar reg{{"build", [](CLI::App& map, int& exit_code) {
  auto a = std::make_shared<BuildArgs>();
  CLI::App* sub = map.add_subcommand(
      "build", "Build a map from scans and poses: scans matched to a TUM file by the time in their names "
               "(cloud_<sec>_<nsec>.vtk) or else in natural name order (scan_2 before scan_10); --register refines each by ICP first");
  sub->add_option("--scans", a->scans, "Folder of point-cloud files (.ply .pcd .vtk .csv .txt .bin)")->required();
  sub->add_option("--poses", a->poses, "TUM file of robot poses T_map_robot (t x y z qx qy qz qw)")->required();
  sub->add_option("--db", a->db, "Map database file (created when missing)")->required();
  sub->add_option("--name", a->name, "Name of the map to create")->required();
  sub->add_flag("--register", a->register_scans, "Refine each scan by ICP against the map before inserting it");
  sub->add_flag("--deskew", a->deskew, "Deskew scans with per-point times using the poses as the motion");
  sub->add_option("--config", a->config, "YAML configuration (default: built-in Table 1 values)");
  sub->add_option("--report", a->report, "Write a per-scan CSV (registration, corrections, insertions)");
  sub->add_option("--sensor", a->sensor, "Sensor name stored in the map's metadata");
  sub->add_option("--max-gap", a->max_gap, "s: poses further apart than this are not interpolated between")
      ->capture_default_str();
  sub->add_option("--max-offset", a->max_offset, "s: a scan this close outside the poses takes the nearest one")
      ->capture_default_str();
  sub->add_flag("--keep-going", a->keep_going, "Leave out scans whose registration fails (exit 1) instead of stopping");
  sub->add_flag("--replace", a->replace, "Replace a map of that name");
  sub->add_flag("--quiet", a->quiet, "No progress bar");
  sub->callback([a, &exit_code] { exit_code = run_build(*a); });
}}};

}  // namespace

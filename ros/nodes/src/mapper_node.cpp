// wiln_mapper: teach (mapping + reference path recording) and repeat-side localization as a ROS 1 node
// (docs/ros.md). Sensors in (points, imu, wheel_odom), icp_odom / pose / map→odom / local_map / diagnostics /
// status out, and WILN's recording services. An ICP failure or any sensor problem is reported (diagnostics,
// status) and the node goes on: only a bad parameter or configuration stops it, at start-up.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "node_support.hpp"
#include "wiln/bag/reader.hpp"
#include "wiln/control/reference_path.hpp"
#include "wiln/core/config.hpp"
#include "wiln/core/error.hpp"
#include "wiln/store/map_database.hpp"
#include "wiln/teach_repeat/local_map_source.hpp"
#include "wiln/teach_repeat/localizer.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"
#include "wiln/teach_repeat/teach_session.hpp"

namespace wiln::ros_nodes {
namespace {

constexpr const char* kNode = "wiln_mapper";
const std::vector<std::string> kSections = {"registration", "prior", "mapping", "store", "path_following", "teach",
                                            "repeat"};

struct Settings {
  std::string config, db, map_name, map_frame, odom_frame, robot_frame;
  bool replace = false;
  double local_map_period = 2.0;
  int pose_decimation = 5;
  int max_pending_sweeps = 3;
  int smoothing_half_window = 5;
};

Isometry3 odometry_at(const std::deque<bag::OdometrySample>& odom, double t) {
  // Linear interpolation of the robot's odometry pose (odom → base_link); nearest end outside the buffer.
  if (odom.empty()) return Isometry3::Identity();
  if (t <= odom.front().t) return odom.front().pose;
  if (t >= odom.back().t) return odom.back().pose;
  for (std::size_t i = 1; i < odom.size(); ++i) {
    if (odom[i].t < t) continue;
    const auto& a = odom[i - 1];
    const auto& b = odom[i];
    const double u = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
    Isometry3 T = Isometry3::Identity();
    T.translation() = (1 - u) * a.pose.translation() + u * b.pose.translation();
    T.linear() = Eigen::Quaterniond(a.pose.rotation()).slerp(u, Eigen::Quaterniond(b.pose.rotation())).toRotationMatrix();
    return T;
  }
  return odom.back().pose;
}

// Moving average of positions over 2w+1 poses of each segment, window shrunk at the segment's ends (which stay
// fixed): the repeat-side version of the recorder's smoothing (RecorderConfig::smoothing_half_window).
ReferenceTrajectory smoothed(const ReferenceTrajectory& in, int w) {
  ReferenceTrajectory out = in;
  std::size_t b = 0;
  while (b < in.size()) {
    std::size_t e = b;
    while (e < in.size() && in[e].segment == in[b].segment) ++e;
    for (std::size_t i = b; i < e; ++i) {
      const std::size_t h = std::min({static_cast<std::size_t>(w), i - b, e - 1 - i});
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (std::size_t j = i - h; j <= i + h; ++j) sum += in[j].pose.translation();
      out[i].pose.translation() = sum / static_cast<double>(2 * h + 1);
    }
    b = e;
  }
  return out;
}

class Mapper {
 public:
  Mapper(const Settings& s, teach_repeat::PipelineConfig pipeline) : s_(s), pipeline_(std::move(pipeline)) {
    odom_pub_ = nh_.advertise<rosmsg::Odometry>("icp_odom", 10);
    pose_pub_ = nh_.advertise<rosmsg::Odometry>("pose", 20);
    tf_pub_ = nh_.advertise<rosmsg::TFMessage>("/tf", 20);
    map_pub_ = nh_.advertise<rosmsg::PointCloud2>("local_map", 1, true);
    diag_pub_ = nh_.advertise<rosmsg::DiagnosticArray>("diagnostics", 20);
    status_pub_ = nh_.advertise<rosmsg::String>("status", 5, true);
    path_pub_ = nh_.advertise<rosmsg::Path>("reference_path", 1, true);
    // Sensor queues: the IMU at 100 Hz must not drop while a teach sweep takes a few hundred ms; sweeps
    // themselves are few (and the newest matter).
    points_sub_ = nh_.subscribe("points", 4, &Mapper::on_points, this);
    imu_sub_ = nh_.subscribe("imu", 2000, &Mapper::on_imu, this);
    wheel_sub_ = nh_.subscribe("wheel_odom", 500, &Mapper::on_wheels, this);
    follower_sub_ = nh_.subscribe("path_follower_state", 5, &Mapper::on_follower_state, this);
    initial_sub_ = nh_.subscribe("initialpose", 1, &Mapper::on_initial_pose, this);
    auto srv = [&](const char* name, bool (Mapper::*f)(rosmsg::Trigger::Request&, rosmsg::Trigger::Response&)) {
      services_.push_back(nh_.advertiseService(name, f, this));
    };
    srv("start_recording", &Mapper::start_recording);
    srv("stop_recording", &Mapper::stop_recording);
    srv("save_map_traj", &Mapper::save_map_traj);
    srv("load_map_traj", &Mapper::load_map_traj);
    srv("load_map_traj_from_end", &Mapper::load_map_traj_from_end);
    srv("clear_trajectory", &Mapper::clear_trajectory);
    srv("smooth_trajectory", &Mapper::smooth_trajectory);
    publish_status();
  }

 private:
  enum class Mode { Idle, Teaching, Localizing };
  using Req = rosmsg::Trigger::Request;
  using Res = rosmsg::Trigger::Response;

  // ---- session-neutral access ----
  bool has_session() const { return teach_ || loc_; }
  bool prior_ready() const { return teach_ ? teach_->prior_ready() : loc_ && loc_->prior_ready(); }
  double prior_newest() const { return teach_ ? teach_->prior_newest() : loc_->prior_newest(); }
  bool localized() const { return teach_ ? teach_->started() : loc_ && loc_->initialized(); }
  Isometry3 robot_pose(double t) const { return teach_ ? teach_->robot_pose(t) : loc_->robot_pose(t); }

  // ---- sensors ----
  void on_imu(const boost::shared_ptr<const rosmsg::Imu>& msg) {
    const auto s = imu_from_msg(*msg, 0);
    if (!std::isfinite(s.t) || !(s.t > 0) || !s.gyro.allFinite() || !s.accel.allFinite()) {
      ++dropped_imu_;
      ROS_WARN_THROTTLE(10.0, "wiln_mapper: %lld IMU messages dropped so far: a zero stamp or a non-finite value",
                        static_cast<long long>(dropped_imu_));
      return;
    }
    if (!has_session()) return;
    // Order, duplicates and a single mis-stamped message are the prior's (prior.max_time_jump). What it cannot
    // survive is its clock going back for good — a bag played again without restarting the mapper, a clock
    // step — so that is detected here and said, instead of every sample being dropped in silence.
    if (prior_ready() && s.t < prior_newest() - 1.0) {
      if (++imu_backwards_ == 50) {
        char b[320];
        std::snprintf(b, sizeof b,
                      "IMU: stamps went back by %.3f s and stayed there (a bag played again without restarting the "
                      "mapper, or a clock step): this session cannot go on; stop_recording / clear_trajectory, then "
                      "start again",
                      prior_newest() - s.t);
        report_error(s.t, b);
      }
      return;
    }
    imu_backwards_ = 0;
    try {
      teach_ ? teach_->add_imu(s) : loc_->add_imu(s);
      if (!localized() && prior_ready()) start_session();
      if (localized() && ++imu_count_ % s_.pose_decimation == 0) publish_pose();
    } catch (const std::exception& e) {
      report_error(s.t, std::string("IMU: ") + e.what());
    }
    guarded_try_process();
  }

  void on_wheels(const boost::shared_ptr<const rosmsg::Odometry>& msg) {
    const auto o = odometry_from_msg(*msg, 0);
    if (!odom_.empty() && !(o.t > odom_.back().t)) return;
    odom_.push_back(o);
    while (odom_.size() > 200) odom_.pop_front();
    if (!has_session()) return;
    try {
      const auto v = bag::to_body_velocity(o);
      teach_ ? teach_->add_body_velocity(v) : loc_->add_body_velocity(v);
    } catch (const std::exception& e) {
      report_error(o.t, std::string("wheel odometry: ") + e.what());
    }
  }

  void on_points(const boost::shared_ptr<const rosmsg::PointCloud2>& msg) {
    const double t = rosmsg::seconds(msg->header.stamp);
    if (!(t > 0)) {  // a node that built the message without copying the header: no time to deskew or localize at
      report_error(t, "points: header stamp is 0 (a filter or nodelet that does not copy the header?): sweep ignored");
      return;
    }
    try {
      PointCloud c = cloud_from_msg(*msg, "points (stamp " + std::to_string(t) + ")", 0);
      if (!has_session()) {
        acknowledge(t, "idle: no teach or repeat session, sweep ignored");
        return;
      }
      pending_.push_back(std::move(c));
      while (static_cast<int>(pending_.size()) > s_.max_pending_sweeps) {
        const PointCloud& old = pending_.front();
        std::string why = "dropped: the mapper is behind (more than ~max_pending_sweeps waiting)";
        // Waiting because the IMU never covers it, not because processing is slow: the clocks disagree.
        if (localized() && sweep_end(old) > prior_newest() + 1.0) {
          char b[240];
          std::snprintf(b, sizeof b,
                        "dropped: the sweep is stamped %.3f s after the newest IMU sample (lidar and IMU on different "
                        "clocks?)",
                        sweep_end(old) - prior_newest());
          why = b;
        }
        acknowledge(old.stamp, why);
        pending_.pop_front();
      }
    } catch (const std::exception& e) {
      report_error(t, std::string("points: ") + e.what());
      return;
    }
    guarded_try_process();
  }

  static double sweep_end(const PointCloud& c) {
    double end = c.stamp;
    if (const auto* d = c.find(descriptor::kTime); d && d->data.size() > 0) end += d->data.maxCoeff();
    return end;
  }

  // Sweeps that will not be processed (a new session, no session): each is acknowledged on diagnostics, as
  // every sweep is (the simulator's lock-step waits for it).
  void drop_pending(const std::string& why) {
    for (const PointCloud& c : pending_) acknowledge(c.stamp, why);
    pending_.clear();
  }

  // No exception may leave a callback: roscpp would end the node (and a teach's unsaved cells with it). (An
  // exception from processing a sweep is caught in try_process; this catches the rest, before the pop.)
  void guarded_try_process() {
    try {
      try_process();
    } catch (const std::exception& e) {
      report_error(pending_.empty() ? 0.0 : pending_.front().stamp, std::string("sweep: ") + e.what());
      if (!pending_.empty()) pending_.pop_front();
    }
  }

  // A sweep is processed once the prior covers its last point (deskewing needs the motion over the sweep).
  void try_process() {
    while (!pending_.empty()) {
      if (!has_session()) {
        drop_pending("idle: no teach or repeat session, sweep ignored");
        return;
      }
      PointCloud& c = pending_.front();
      if (!localized()) {
        acknowledge(c.stamp, "waiting for the prior (IMU attitude initialisation)");
        pending_.pop_front();
        continue;
      }
      if (prior_newest() < sweep_end(c)) return;
      PointCloud sweep = std::move(c);
      pending_.pop_front();
      const double stamp = sweep.stamp;
      try {
        process(std::move(sweep));
      } catch (const std::exception& e) {  // this sweep's, reported under its stamp (process() acknowledges none)
        report_error(stamp, std::string("sweep: ") + e.what());
      }
    }
  }

  void process(PointCloud sweep) {
    const double stamp = sweep.stamp;
    const auto wall0 = std::chrono::steady_clock::now();
    teach_repeat::SweepLocalization loc;
    std::shared_ptr<const registration::Reference> reference;
    std::int64_t local_points = 0;
    std::string map_error;
    try {
      if (teach_) {
        auto rec = teach_->process_sweep(std::move(sweep));
        map_error = std::move(rec.map_error);  // this or an earlier sweep's map job (it names it); this one goes on
        loc = std::move(rec.localization);
        local_points = rec.local_map_points;
        reference = teach_->local_reference();
      } else {
        reference = map_->reference_at(loc_->lidar_pose(stamp));
        if (!reference) {
          loc.t = stamp;
          loc.cause = "no map near the robot";
        } else {
          loc = loc_->localize(sweep, reference);
        }
        local_points = map_->local_points();
      }
    } catch (const std::exception& e) {
      // Never fatal: the sweep is reported and skipped, the next one is tried.
      report_error(stamp, std::string("sweep: ") + e.what());
      return;
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();
    if (loc_) update_repeat_state(loc);
    if (loc.accepted) {
      last_cause_.clear();
      if (teach_ || localized_) publish_localization(loc);
    } else {
      last_cause_ = loc.cause;
      ++rejected_;
    }
    if (!map_error.empty()) {
      ++errors_;
      ROS_WARN_THROTTLE(1.0, "wiln_mapper: map: %s", map_error.c_str());
    }
    publish_diagnostics(stamp, loc, ms, local_points, map_error);
    if (reference && loc.t - last_map_t_ >= s_.local_map_period) {
      last_map_t_ = loc.t;
      publish_local_map(*reference, loc.t);
    }
    publish_status();
  }

  void update_repeat_state(const teach_repeat::SweepLocalization& loc) {
    const auto& r = pipeline_.repeat;
    if (localized_) return;
    ++init_seen_;
    init_good_ = loc.accepted ? init_good_ + 1 : 0;
    if (init_good_ >= r.init_sweeps) {
      localized_ = true;
      refused_.clear();
    } else if (init_seen_ >= r.init_attempts && refused_.empty()) {
      refused_ = "initialization refused after " + std::to_string(init_seen_) + " sweeps: " +
                 (loc.cause.empty() ? "too few consecutive accepted registrations" : loc.cause) +
                 " (give the pose on initialpose, or load again)";
    }
  }

  void start_session() {
    const double t = prior_newest();
    if (teach_) {
      teach_->start(Isometry3::Identity(), t);  // 𝒢 is the robot frame at the teach's start
    } else {
      loc_->initialize(initial_pose_ ? *initial_pose_ : path_.front().pose, t);
      init_seen_ = init_good_ = 0;
      localized_ = false;
    }
    publish_status();
  }

  // ---- outputs ----
  rosmsg::Odometry odometry_msg(double t, const Isometry3& T) const {
    rosmsg::Odometry m;
    m.header.stamp = rosmsg::to_ros_time(t, "icp_odom");
    m.header.frame_id = s_.map_frame;
    m.child_frame_id = s_.robot_frame;
    rosmsg::set_pose(m.pose.pose, T);
    if (!odom_.empty()) m.twist.twist = odom_msg_twist();
    return m;
  }
  geometry_msgs::Twist_<rosmsg::A> odom_msg_twist() const {
    geometry_msgs::Twist_<rosmsg::A> tw;
    tw.linear.x = odom_.back().linear.x();
    tw.angular.z = odom_.back().angular.z();
    return tw;
  }

  void publish_localization(const teach_repeat::SweepLocalization& loc) {
    odom_pub_.publish(odometry_msg(loc.t, loc.map_robot));
    // map → odom such that map → odom → base_link (the robot's own odometry) is the ICP pose.
    if (odom_.empty()) return;
    const double t = std::min(loc.t, odom_.back().t);
    try {
      const Isometry3 map_odom = robot_pose(t) * odometry_at(odom_, t).inverse();
      rosmsg::TFMessage tf;
      rosmsg::TransformStamped ts;
      ts.header.stamp = rosmsg::to_ros_time(loc.t, "tf");
      ts.header.frame_id = s_.map_frame;
      ts.child_frame_id = s_.odom_frame;
      rosmsg::set_transform(ts.transform, map_odom);
      tf.transforms.push_back(ts);
      tf_pub_.publish(tf);
    } catch (const std::exception&) {
      // The prior no longer covers that odometry sample (history trimmed): skip this transform.
    }
  }

  void publish_pose() {
    const double t = prior_newest();
    try {
      pose_pub_.publish(odometry_msg(t, robot_pose(t)));
    } catch (const std::exception& e) {
      report_error(t, std::string("pose: ") + e.what());
    }
  }

  // `map_error`: a teach's map job that failed since the previous sweep: a second status, "wiln_mapper: map",
  // in the same message (the simulator's lock-step counts one message per sweep).
  void publish_diagnostics(double stamp, const teach_repeat::SweepLocalization& loc, double ms,
                           std::int64_t local_points, const std::string& map_error) {
    rosmsg::DiagnosticArray a;
    a.header.stamp = rosmsg::to_ros_time(std::max(stamp, 1e-6), "diagnostics");
    rosmsg::DiagnosticStatus st;
    st.name = "wiln_mapper: registration";
    st.hardware_id = s_.robot_frame;
    st.level = loc.accepted ? rosmsg::DiagnosticStatus::OK : rosmsg::DiagnosticStatus::WARN;
    st.message = loc.accepted ? "accepted" : "rejected: " + loc.cause;
    auto kv = [&](const std::string& k, const std::string& v) {
      rosmsg::KeyValue x;
      x.key = k;
      x.value = v;
      st.values.push_back(x);
    };
    auto num = [&](const std::string& k, double v) {
      char b[64];
      std::snprintf(b, sizeof b, "%.6g", v);
      kv(k, b);
    };
    const auto& icp = loc.icp;
    kv("mode", teach_ ? "teach" : "repeat");
    kv("accepted", loc.accepted ? "true" : "false");
    kv("stop_reason", icp.iterations > 0 ? registration::to_string(icp.stop_reason) : "");
    num("iterations", icp.iterations);
    num("residual_m", icp.residual);
    num("overlap", icp.overlap);
    // Localizability (report §6.1): the weakest direction of the point-to-plane normal matrix, alone and
    // relative to the strongest (near 0: a corridor or a plain, ICP slides along it).
    if (icp.eigenvalues.size() > 0) {
      num("min_eigenvalue", icp.eigenvalues.minCoeff());
      num("localizability", icp.eigenvalues.maxCoeff() > 0 ? icp.eigenvalues.minCoeff() / icp.eigenvalues.maxCoeff() : 0);
    }
    num("reading_points", static_cast<double>(icp.reading_points));
    num("jump_translation_m", loc.jump_translation);
    num("jump_rotation_rad", loc.jump_rotation);
    num("processing_ms", ms);
    num("local_map_points", static_cast<double>(local_points));
    num("rejected_sweeps", static_cast<double>(rejected_));
    num("errors", static_cast<double>(errors_));
    a.status.push_back(st);
    if (!map_error.empty()) {
      rosmsg::DiagnosticStatus m;
      m.name = "wiln_mapper: map";
      m.hardware_id = s_.robot_frame;
      m.level = rosmsg::DiagnosticStatus::ERROR;
      m.message = map_error;
      a.status.push_back(m);
    }
    diag_pub_.publish(a);
  }

  // Diagnostics for a sweep that was not registered (idle, dropped): the simulator's lock-step waits for one
  // diagnostics message per sweep.
  void acknowledge(double stamp, const std::string& what) {
    publish_registration_status(stamp, rosmsg::DiagnosticStatus::OK, what);
  }

  // One "wiln_mapper: registration" status on /diagnostics, stamped with the sweep's time.
  void publish_registration_status(double stamp, std::uint8_t level, const std::string& what) {
    rosmsg::DiagnosticArray a;
    a.header.stamp = rosmsg::to_ros_time(std::max(stamp, 1e-6), "diagnostics");
    rosmsg::DiagnosticStatus st;
    st.name = "wiln_mapper: registration";
    st.level = level;
    st.message = what;
    a.status.push_back(st);
    diag_pub_.publish(a);
  }

  // Never throws: it is the last word of the catch blocks around a sweep (a throw from here would make the caller
  // drop the next, unrelated sweep as well).
  void report_error(double stamp, const std::string& what) noexcept {
    try {
      ++errors_;
      last_cause_ = what;
      ROS_WARN_THROTTLE(1.0, "wiln_mapper: %s", what.c_str());
      publish_registration_status(stamp, rosmsg::DiagnosticStatus::ERROR, what);
      publish_status();
    } catch (const std::exception& e) {
      ROS_ERROR("wiln_mapper: could not report '%s': %s", what.c_str(), e.what());
    } catch (...) {
      ROS_ERROR("wiln_mapper: could not report '%s'", what.c_str());
    }
  }

  void publish_local_map(const registration::Reference& ref, double t) {
    PointCloud c(PointCloud::Points(ref.centered_points()));
    c.points().colwise() += ref.mean().cast<float>();
    c.stamp = t;
    c.frame = s_.map_frame;
    map_pub_.publish(rosmsg::to_point_cloud2(c, "local_map"));
  }

  void publish_path() {
    rosmsg::Path p;
    p.header.frame_id = s_.map_frame;
    if (!path_.empty()) p.header.stamp = rosmsg::to_ros_time(std::max(path_.front().t, 1e-6), "reference_path");
    for (const auto& r : path_) {
      rosmsg::PoseStamped ps;
      ps.header.frame_id = s_.map_frame;
      ps.header.stamp = rosmsg::to_ros_time(std::max(r.t, 1e-6), "reference_path");
      // The segment and driving direction the controller needs (nav_msgs/Path has no field for them).
      ps.header.seq = static_cast<std::uint32_t>(r.segment) * 2u + (r.direction < 0 ? 1u : 0u);
      rosmsg::set_pose(ps.pose, r.pose);
      p.poses.push_back(ps);
    }
    path_pub_.publish(p);
  }

  std::string status_text() const {
    if (teach_) {
      if (!teach_->started()) return "TEACHING: map '" + teach_name_ + "' (waiting for the IMU to initialise)";
      return "TEACHING";
    }
    if (loc_) {
      if (!refused_.empty()) return "STOPPED: " + refused_;
      const bool driving = follower_state_.rfind("REPEATING", 0) == 0 || follower_state_.rfind("STOPPED", 0) == 0 ||
                           follower_state_.rfind("GOAL_REACHED", 0) == 0;
      if (driving && follower_state_ == "REPEATING" && !last_cause_.empty())
        return "STOPPED: localization: " + last_cause_;
      if (driving) return follower_state_;
      if (!loc_->initialized()) return "IDLE: map '" + loaded_ + "' loaded, waiting for the IMU";
      if (!localized_) return "IDLE: map '" + loaded_ + "' loaded, localizing";
      return "IDLE: map '" + loaded_ + "' loaded, localized";
    }
    return "IDLE";
  }

  void publish_status() {
    const std::string s = status_text();
    if (s == last_status_) return;
    last_status_ = s;
    status_pub_.publish(string_msg(s));
    ROS_INFO("wiln_mapper: status %s", s.c_str());
  }

  void on_follower_state(const boost::shared_ptr<const rosmsg::String>& m) {
    follower_state_ = m->data;
    publish_status();
  }

  void on_initial_pose(const boost::shared_ptr<const rosmsg::PoseWithCovarianceStamped>& m) {
    if (!loc_) {
      ROS_WARN("wiln_mapper: initialpose ignored: no map loaded");
      return;
    }
    if (!m->header.frame_id.empty() && m->header.frame_id != s_.map_frame) {
      ROS_WARN("wiln_mapper: initialpose ignored: given in frame '%s', the map frame is '%s'", m->header.frame_id.c_str(),
               s_.map_frame.c_str());
      return;
    }
    initial_pose_ = planar_on_path(rosmsg::pose_of(m->pose.pose));
    refused_.clear();
    if (loc_->prior_ready()) start_session();
  }

  // rviz's "2D Pose Estimate" gives x, y and yaw only (z = 0, level): the height, roll and pitch are those of the
  // taught pose nearest to it (the robot stands on the same trail), so that a repeat starting on a slope or away
  // from the map's z = 0 is not refused for a "jump" the operator never meant.
  Isometry3 planar_on_path(const Isometry3& given) const {
    if (path_.empty()) return given;
    const Eigen::Vector2d xy = given.translation().head<2>();
    std::size_t best = 0;
    for (std::size_t i = 1; i < path_.size(); ++i)
      if ((path_[i].pose.translation().head<2>() - xy).squaredNorm() <
          (path_[best].pose.translation().head<2>() - xy).squaredNorm())
        best = i;
    const Eigen::Vector3d rpy = rpy_of(path_[best].pose.linear());
    return from_xyz_rpy(xy.x(), xy.y(), path_[best].pose.translation().z(), rpy.x(), rpy.y(), yaw_of(given.linear()));
  }

  // ---- services ----
  std::string param_string(const char* name, const std::string& def) {
    // Read at call time, so that `rosparam set ~map_name B` before a call selects the map.
    XmlRpc::XmlRpcValue v;
    if (!pn_.getParam(name, v)) return def;
    if (v.getType() != XmlRpc::XmlRpcValue::TypeString)
      throw Error(std::string("parameter ~") + name + " must be a string");
    return static_cast<std::string>(v);
  }
  bool param_bool(const char* name, bool def) {
    XmlRpc::XmlRpcValue v;
    if (!pn_.getParam(name, v)) return def;
    if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean) throw Error(std::string("parameter ~") + name + " must be a bool");
    return static_cast<bool>(v);
  }

  static bool reply(Res& res, bool ok, const std::string& msg) {
    res.success = ok;
    res.message = msg;
    if (ok) {
      ROS_INFO("wiln_mapper: %s", msg.c_str());
    } else {
      ROS_WARN("wiln_mapper: %s", msg.c_str());
    }
    return true;
  }

  bool start_recording(Req&, Res& res) {
    if (teach_) return reply(res, false, "start_recording: already teaching map '" + teach_name_ + "'");
    if (loc_) return reply(res, false, "start_recording: map '" + loaded_ + "' is loaded; call clear_trajectory first");
    try {
      const std::string db = param_string("db", s_.db), name = param_string("map_name", s_.map_name);
      store::MapMetadata meta;
      meta.cell_size = pipeline_.mapping.cell_size;
      meta.sensor = "ROS topic " + points_sub_.getTopic();
      meta.config_yaml = pipeline_.yaml;
      meta.extra = {{"source", "wiln_mapper (ROS)"}};
      teach_ = std::make_unique<teach_repeat::TeachSession>(pipeline_, db, name, meta, param_bool("replace", s_.replace));
      teach_name_ = name;
      teach_db_ = db;
      drop_pending("dropped: a teach starts");
      imu_backwards_ = 0;
      imu_count_ = 0;
      rejected_ = 0;
      last_cause_.clear();
      publish_status();
      return reply(res, true, "teaching map '" + name + "' in " + db);
    } catch (const std::exception& e) {
      teach_.reset();
      return reply(res, false, std::string("start_recording: ") + e.what());
    }
  }

  bool finish_teach(Res& res, const char* service) {
    if (!teach_) return reply(res, false, std::string(service) + ": not teaching");
    try {
      const std::int64_t sweeps = teach_->sweeps(), rejected = teach_->rejected_sweeps();
      const auto path = teach_->finish();
      const auto map_failure = teach_->take_map_failure();
      teach_.reset();
      last_taught_ = teach_name_;
      publish_status();
      const double length = control::ReferencePath(path).length();
      char b[256];
      std::snprintf(b, sizeof b, "map '%s' saved in %s: %zu reference poses, %.1f m, %lld sweeps (%lld rejected)",
                    teach_name_.c_str(), teach_db_.c_str(), path.size(), length, static_cast<long long>(sweeps),
                    static_cast<long long>(rejected));
      if (map_failure) {
        ROS_WARN("wiln_mapper: map: %s", map_failure->c_str());
        return reply(res, true, std::string(b) + "; but map jobs failed during the teach (the map's metadata says "
                                                 "so): " + *map_failure);
      }
      return reply(res, true, b);
    } catch (const std::exception& e) {
      // The session's destructor keeps what was committed and marks the map incomplete (a replacement: the
      // staging map; the old map stays as it was).
      const std::string stored = teach_->stored_name();
      teach_.reset();
      publish_status();
      return reply(res, false, std::string(service) + ": " + e.what() +
                                   (stored == teach_name_ ? " (map '" + teach_name_ + "' left marked incomplete)"
                                                          : " (map '" + teach_name_ + "' unchanged; what was taught is in '" +
                                                                stored + "', marked incomplete)"));
    }
  }

  bool stop_recording(Req&, Res& res) { return finish_teach(res, "stop_recording"); }

  bool save_map_traj(Req&, Res& res) {
    // The database commits cells as the teach goes; what "saving" adds is the reference path and the
    // complete mark, i.e. finishing the teach.
    if (teach_) return finish_teach(res, "save_map_traj");
    if (!last_taught_.empty())
      return reply(res, true, "map '" + last_taught_ + "' is already saved in " + teach_db_ + " (saved at stop_recording)");
    return reply(res, false, "save_map_traj: nothing taught in this session");
  }

  bool load(Res& res, bool from_end) {
    const char* service = from_end ? "load_map_traj_from_end" : "load_map_traj";
    if (teach_) return reply(res, false, std::string(service) + ": teaching; call stop_recording first");
    try {
      const std::string db = param_string("db", s_.db), name = param_string("map_name", s_.map_name);
      ReferenceTrajectory traj;
      {
        store::MapDatabase database(db, store::MapDatabase::Access::ReadOnly);
        traj = database.read_trajectory(name, "path");
      }
      control::ReferencePath path(traj);
      if (from_end) path = path.reversed();
      auto map = teach_repeat::open_repeat_map(pipeline_, db, name);
      auto loc = std::make_unique<teach_repeat::Localizer>(teach_repeat::LocalizerConfig{
          pipeline_.localizer.prior, pipeline_.localizer.icp, pipeline_.repeat.checks});
      path_ = path.trajectory();
      map_ = std::move(map);
      loc_ = std::move(loc);
      loaded_ = name + (from_end ? " (from its end)" : "");
      initial_pose_.reset();
      refused_.clear();
      localized_ = false;
      init_seen_ = init_good_ = 0;
      drop_pending("dropped: a map was loaded");
      imu_backwards_ = 0;
      last_cause_.clear();
      last_map_t_ = -1e9;
      publish_path();
      publish_status();
      char b[256];
      std::snprintf(b, sizeof b, "loaded map '%s'%s from %s: %zu reference poses, %.1f m; the robot must start at the "
                    "path's first pose (or give it on initialpose)",
                    name.c_str(), from_end ? " from its end" : "", db.c_str(), path_.size(), path.length());
      return reply(res, true, b);
    } catch (const std::exception& e) {
      return reply(res, false, std::string(service) + ": " + e.what());
    }
  }
  bool load_map_traj(Req&, Res& res) { return load(res, false); }
  bool load_map_traj_from_end(Req&, Res& res) { return load(res, true); }

  bool clear_trajectory(Req&, Res& res) {
    if (teach_) return reply(res, false, "clear_trajectory: teaching; call stop_recording first");
    if (!loc_) return reply(res, true, "nothing loaded");
    loc_.reset();
    map_.reset();
    path_.clear();
    publish_path();  // an empty path: the follower forgets it
    const std::string was = loaded_;
    loaded_.clear();
    publish_status();
    return reply(res, true, "cleared map '" + was + "'");
  }

  bool smooth_trajectory(Req&, Res& res) {
    if (!loc_ || path_.size() < 3) return reply(res, false, "smooth_trajectory: no path loaded (load_map_traj first)");
    const int w = s_.smoothing_half_window;
    path_ = smoothed(path_, w);
    publish_path();
    return reply(res, true, "smoothed the loaded path (moving average over " + std::to_string(2 * w + 1) +
                                " poses per segment, ends fixed; the database is unchanged)");
  }

  Settings s_;
  teach_repeat::PipelineConfig pipeline_;
  ros::NodeHandle nh_, pn_{"~"};
  ros::Publisher odom_pub_, pose_pub_, tf_pub_, map_pub_, diag_pub_, status_pub_, path_pub_;
  ros::Subscriber points_sub_, imu_sub_, wheel_sub_, follower_sub_, initial_sub_;
  std::vector<ros::ServiceServer> services_;

  std::unique_ptr<teach_repeat::TeachSession> teach_;
  std::string teach_name_, teach_db_, last_taught_;
  std::unique_ptr<teach_repeat::Localizer> loc_;
  std::unique_ptr<teach_repeat::LocalMapSource> map_;
  ReferenceTrajectory path_;
  std::string loaded_;
  std::optional<Isometry3> initial_pose_;
  bool localized_ = false;
  int init_seen_ = 0, init_good_ = 0;
  std::string refused_;

  std::deque<PointCloud> pending_;
  std::deque<bag::OdometrySample> odom_;
  double last_map_t_ = -1e9;
  int imu_backwards_ = 0;  // IMU samples in a row stamped > 1 s before the prior's newest
  std::int64_t imu_count_ = 0, dropped_imu_ = 0, rejected_ = 0, errors_ = 0;
  std::string last_cause_, follower_state_ = "IDLE", last_status_;
};

}  // namespace
}  // namespace wiln::ros_nodes

int main(int argc, char** argv) {
  using namespace wiln::ros_nodes;
  ros::init(argc, argv, kNode);
  ros::NodeHandle nh;
  Settings s;
  wiln::teach_repeat::PipelineConfig pipeline;
  configure_node(
      kNode, kSections,
      [&](Params& p) {
        s.config = p.get_string("config", default_config_path());
        s.db = p.get_string("db", "wiln_maps.db");
        s.map_name = p.get_string("map_name", "map");
        s.replace = p.get_bool("replace", false);
        s.map_frame = p.get_string("map_frame", "map");
        s.odom_frame = p.get_string("odom_frame", "odom");
        s.robot_frame = p.get_string("robot_frame", "base_link");
        s.local_map_period = p.get_double("local_map_period", 2.0, 0.0, 3600.0);
        s.pose_decimation = p.get_int("pose_decimation", 5, 1, 1000);
        s.max_pending_sweeps = p.get_int("max_pending_sweeps", 3, 1, 100);
        s.smoothing_half_window = p.get_int("smoothing_half_window", 5, 1, 100);
        return s.config;
      },
      [&](const YAML::Node&, const std::string& text, const std::string& origin) {
        pipeline = wiln::teach_repeat::read_pipeline_config(wiln::config::Document::from_string(text, origin), text);
      });
  // Online, the prior's history is needed for a sweep or two (deskew, the map → odom transform): "keep
  // everything" (the offline default) would grow by ≈ 23 MB an hour.
  auto& history = pipeline.localizer.prior.integrator.trajectory.max_duration;
  if (history == 0) history = 120.0;
  Mapper mapper(s, std::move(pipeline));
  ros::spin();
  return 0;
}

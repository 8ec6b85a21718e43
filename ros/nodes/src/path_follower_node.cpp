// wiln_path_follower: the orthogonal-exponential controller (report §3.5, src/wiln/control) as a ROS 1 node
// (docs/ros.md). It follows the reference path the mapper publishes (reference_path, latched) from the pose
// the mapper publishes at the prior's rate (pose), and stops the robot — zero cmd_vel — when the localization
// goes stale (no accepted icp_odom for ~localization_timeout, no pose, or poses older than max_pose_age), on
// cancel_trajectory, at the goal, and on the controller's own safety stops.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "node_support.hpp"
#include "wiln/control/oe_controller.hpp"
#include "wiln/control/reference_path.hpp"
#include "wiln/core/config.hpp"
#include "wiln/core/error.hpp"

namespace wiln::ros_nodes {
namespace {

constexpr const char* kNode = "wiln_path_follower";

struct Settings {
  std::string config, map_frame;
  double localization_timeout = 0.5;
  double max_pose_age = 0.5;  // s behind the node's clock; 0: not checked (poses stamped on another clock)
  double driven_path_spacing = 0.1;
};

class Follower {
 public:
  Follower(const Settings& s, control::ControllerConfig c) : s_(s), config_(c) {
    cmd_pub_ = nh_.advertise<rosmsg::Twist>("cmd_vel", 5);
    planned_pub_ = nh_.advertise<rosmsg::Path>("planned_path", 1, true);
    driven_pub_ = nh_.advertise<rosmsg::Path>("driven_path", 1, true);
    state_pub_ = nh_.advertise<rosmsg::String>("path_follower_state", 5, true);
    path_sub_ = nh_.subscribe("reference_path", 1, &Follower::on_path, this);
    pose_sub_ = nh_.subscribe("pose", 5, &Follower::on_pose, this);
    icp_sub_ = nh_.subscribe("icp_odom", 5, &Follower::on_icp, this);
    services_.push_back(nh_.advertiseService("play_line", &Follower::play_line, this));
    services_.push_back(nh_.advertiseService("cancel_trajectory", &Follower::cancel_trajectory, this));
    set_state("IDLE");
    // The pose comes from the mapper's IMU callback: when the mapper dies or the IMU stops, no pose comes at all,
    // and a check inside on_pose would never run. This timer stops the robot then (it resumes with the poses).
    watchdog_ = nh_.createTimer(ros::Duration(std::max(0.02, s_.localization_timeout / 5)), &Follower::on_watchdog, this);
  }

 private:
  void on_watchdog(const ros::TimerEvent&) {
    if (!playing_) return;
    const ros::Time now = ros::Time::now();
    const double since_stale = last_stale_pose_.isZero() ? -1.0 : (now - last_stale_pose_).toSec();
    if (since_stale >= 0 && since_stale <= s_.localization_timeout) {
      publish_cmd(0, 0);  // poses do come, too old: the state already says so (not "no pose")
      return;
    }
    if (last_pose_received_.isZero() || (now - last_pose_received_).toSec() > s_.localization_timeout) {
      publish_cmd(0, 0);
      char b[200];
      std::snprintf(b, sizeof b, "STOPPED: no pose from the mapper for more than %.2f s (mapper down, or no IMU)",
                    s_.localization_timeout);
      set_state(b);
    }
  }

  using Req = rosmsg::Trigger::Request;
  using Res = rosmsg::Trigger::Response;

  void on_path(const boost::shared_ptr<const rosmsg::Path>& m) {
    if (playing_) stop("STOPPED: the reference path changed");
    controller_.reset();
    ReferenceTrajectory traj;
    for (const auto& ps : m->poses) {
      ReferencePose r;
      r.t = rosmsg::seconds(ps.header.stamp);
      r.pose = rosmsg::pose_of(ps.pose);
      r.segment = static_cast<std::int32_t>(ps.header.seq / 2);
      r.direction = ps.header.seq % 2 ? -1 : 1;
      traj.push_back(r);
    }
    planned_ = *m;
    planned_pub_.publish(planned_);
    if (traj.empty()) {
      set_state("IDLE");
      return;
    }
    try {
      controller_ = std::make_unique<control::OrthogonalExponentialController>(control::ReferencePath(traj), config_);
      set_state("IDLE: path of " + std::to_string(traj.size()) + " poses received");
    } catch (const std::exception& e) {
      set_state(std::string("STOPPED: unusable reference path: ") + e.what());
    }
  }

  void on_icp(const boost::shared_ptr<const rosmsg::Odometry>& m) { last_icp_ = rosmsg::seconds(m->header.stamp); }

  void on_pose(const boost::shared_ptr<const rosmsg::Odometry>& m) {
    const ros::Time now = ros::Time::now();
    // A backlog (the mapper resuming after a stall, a congested link) delivers poses of where the robot was:
    // steering on them is steering blind. They do not count as poses for the watchdog either.
    const double age = (now - m->header.stamp).toSec();
    if (s_.max_pose_age > 0 && age > s_.max_pose_age) {
      last_stale_pose_ = now;
      if (!playing_) return;
      publish_cmd(0, 0);
      char b[200];
      std::snprintf(b, sizeof b, "STOPPED: the poses from the mapper are more than %.2f s old (a backlog; or their "
                    "stamps are on another clock: max_pose_age 0 turns this check off)", s_.max_pose_age);
      set_state(b);
      return;
    }
    last_pose_received_ = now;
    last_stale_pose_ = ros::Time();  // fresh again: the watchdog judges by the fresh poses alone
    if (!playing_ || !controller_) return;
    const double t = rosmsg::seconds(m->header.stamp);
    const Isometry3 pose = rosmsg::pose_of(m->pose.pose);
    if (!(t - last_icp_ <= s_.localization_timeout)) {
      // Stale localization: hold the robot; resume by itself once accepted sweeps come again.
      publish_cmd(0, 0);
      // (A fixed text: the state is latched and logged on every change, and this repeats at the pose rate.)
      char b[160];
      std::snprintf(b, sizeof b, "STOPPED: localization: no accepted registration for more than %.2f s",
                    s_.localization_timeout);
      set_state(b);
      return;
    }
    control::ControlOutput out;
    try {
      out = controller_->update(pose);
    } catch (const std::exception& e) {
      stop(std::string("STOPPED: controller: ") + e.what());
      return;
    }
    if (out.status == control::ControlStatus::GoalReached) {
      stop("GOAL_REACHED");
      return;
    }
    if (control::is_stopped(out.status)) {
      stop(std::string("STOPPED: ") + control::status_name(out.status));
      return;
    }
    publish_cmd(out.command.v, out.command.omega);
    set_state("REPEATING");
    append_driven(m->header.stamp, pose);
  }

  void append_driven(const ros::Time& stamp, const Isometry3& pose) {
    if (!driven_.poses.empty()) {
      const auto& last = driven_.poses.back().pose.position;
      const Eigen::Vector2d d(pose.translation().x() - last.x, pose.translation().y() - last.y);
      if (d.norm() < s_.driven_path_spacing) return;
    }
    rosmsg::PoseStamped ps;
    ps.header.frame_id = s_.map_frame;
    ps.header.stamp = stamp;
    rosmsg::set_pose(ps.pose, pose);
    driven_.poses.push_back(ps);
    driven_.header.stamp = stamp;
    driven_pub_.publish(driven_);
  }

  void publish_cmd(double v, double w) {
    rosmsg::Twist t;
    t.linear.x = v;
    t.angular.z = w;
    cmd_pub_.publish(t);
  }

  void stop(const std::string& why) {
    playing_ = false;
    publish_cmd(0, 0);
    set_state(why);
  }

  void set_state(const std::string& s) {
    if (s == state_) return;
    state_ = s;
    state_pub_.publish(string_msg(s));
    ROS_INFO("wiln_path_follower: %s", s.c_str());
  }

  static bool reply(Res& res, bool ok, const std::string& msg) {
    res.success = ok;
    res.message = msg;
    return true;
  }

  bool play_line(Req&, Res& res) {
    if (!controller_) return reply(res, false, "play_line: no reference path (call load_map_traj on the mapper)");
    if (playing_) return reply(res, false, "play_line: already repeating");
    controller_->reset();  // a new start: project on the path from scratch, unlatch a previous stop
    driven_ = rosmsg::Path();
    driven_.header.frame_id = s_.map_frame;
    playing_ = true;
    last_pose_received_ = ros::Time::now();  // the watchdog counts from the start
    last_stale_pose_ = ros::Time();
    set_state("REPEATING");
    return reply(res, true, "repeating the loaded path (" + std::to_string(controller_->path().size()) + " poses, " +
                                std::to_string(controller_->path().length()) + " m)");
  }

  bool cancel_trajectory(Req&, Res& res) {
    if (!playing_) return reply(res, true, "not repeating");
    stop("STOPPED: cancelled (cancel_trajectory)");
    return reply(res, true, "cancelled; the robot is stopped");
  }

  Settings s_;
  control::ControllerConfig config_;
  ros::NodeHandle nh_;
  ros::Publisher cmd_pub_, planned_pub_, driven_pub_, state_pub_;
  ros::Subscriber path_sub_, pose_sub_, icp_sub_;
  std::vector<ros::ServiceServer> services_;
  ros::Timer watchdog_;
  ros::Time last_pose_received_, last_stale_pose_;
  std::unique_ptr<control::OrthogonalExponentialController> controller_;
  rosmsg::Path planned_, driven_;
  bool playing_ = false;
  double last_icp_ = -1e300;
  std::string state_;
};

}  // namespace
}  // namespace wiln::ros_nodes

int main(int argc, char** argv) {
  using namespace wiln::ros_nodes;
  ros::init(argc, argv, kNode);
  ros::NodeHandle nh;
  Settings s;
  wiln::control::ControllerConfig controller;
  configure_node(
      kNode, {"path_following"},
      [&](Params& p) {
        s.config = p.get_string("config", default_config_path());
        s.map_frame = p.get_string("map_frame", "map");
        s.localization_timeout = p.get_double("localization_timeout", 0.5, 0.01, 60.0);
        s.max_pose_age = p.get_double("max_pose_age", 0.5, 0.0, 60.0);
        s.driven_path_spacing = p.get_double("driven_path_spacing", 0.1, 0.0, 100.0);
        return s.config;
      },
      [&](const YAML::Node&, const std::string& text, const std::string& origin) {
        controller = wiln::control::read_controller_config(
            wiln::config::Document::from_string(text, origin).section("path_following"));
      });
  Follower follower(s, controller);
  ros::spin();
  return 0;
}

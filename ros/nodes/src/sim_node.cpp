// wiln_sim: the wiln simulator (src/wiln/sim) as a ROS 1 node (docs/ros.md). Publishes the robot's sensors with
// the message types and topics of the simulator's bags (ros/bag/src/sim_bag.cpp), the ground truth, /tf_static
// extrinsics and /clock; drives the robot from cmd_vel, or with the scripted teach operator on request.
//
// Time. The node owns the clock (nodes run with /use_sim_time): ROS time = simulated time + ~epoch. Two
// pacing mechanisms, both optional: ~rate, a real-time factor (0 = as fast as the CPU allows), and lock-step
// on ~sync_topic (the mapper's diagnostics, one per sweep received): sweep k is published only once sweep k−1
// was acknowledged, so a mapper slower than real time stalls the simulated world instead of losing sweeps —
// the in-process closed loop's contract (src/wiln/closed_loop). A missing acknowledgement is waited for
// ~sync_timeout wall seconds, then the simulator goes on (warned) until acknowledgements come again.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "node_support.hpp"
#include "wiln/bag/sim_bag.hpp"
#include "wiln/core/config.hpp"
#include "wiln/core/error.hpp"
#include "wiln/sim/operator.hpp"
#include "wiln/sim/simulator.hpp"
#include "wiln/sim/world_io.hpp"

namespace wiln::ros_nodes {
namespace {

constexpr const char* kNode = "wiln_sim";

struct Settings {
  std::string config, world, path, robot_frame, odom_frame, world_frame;
  int world_seed = 3, seed = 1;
  double rate = 1.0, epoch = 1e9, step = 0.05, cmd_timeout = 0.5, sync_timeout = 5.0, operator_duration = 0;
  std::string sync_topic;
  double start_x = NAN, start_y = NAN, start_yaw = NAN;
};

class SimNode {
 public:
  SimNode(const Settings& s, sim::SimConfig config)
      : s_(s), config_(std::move(config)), odom_(config_.vehicle.track_width) {}

  int run() {
    std::unique_ptr<sim::World> world;
    try {
      const auto t0 = std::chrono::steady_clock::now();
      world = std::make_unique<sim::World>(s_.world.empty() ? sim::generate_world(config_.world, s_.world_seed)
                                                              : sim::load_world(s_.world));
      sim_ = std::make_unique<sim::Simulator>(*world, config_, static_cast<std::uint64_t>(s_.seed));
      path_ = world->paths.drive_path(s_.path);
      ROS_INFO("wiln_sim: world ready in %.1f s (path %s, %.0f m)",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), s_.path.c_str(),
               path_.length());
    } catch (const std::exception& e) {
      fail(kNode, e.what());
    }
    start_pose();
    sim_->reset(start_[0], start_[1], start_[2]);

    clock_pub_ = nh_.advertise<rosmsg::Clock>("/clock", 10);
    points_pub_ = nh_.advertise<rosmsg::PointCloud2>("lidar/points", 4);
    imu_pub_ = nh_.advertise<rosmsg::Imu>("imu/data", 200);
    wheel_pub_ = nh_.advertise<rosmsg::Odometry>("wheel_odom", 50);
    truth_pub_ = nh_.advertise<rosmsg::Odometry>("ground_truth/odom", 200);
    tf_pub_ = nh_.advertise<rosmsg::TFMessage>("/tf", 50);
    tf_static_pub_ = nh_.advertise<rosmsg::TFMessage>("/tf_static", 1, true);
    state_pub_ = pn_.advertise<rosmsg::String>("state", 5, true);
    cmd_sub_ = nh_.subscribe("cmd_vel", 5, &SimNode::on_cmd, this);
    if (!s_.sync_topic.empty()) sync_sub_ = nh_.subscribe(s_.sync_topic, 50, &SimNode::on_sync, this);
    services_.push_back(pn_.advertiseService("drive_operator", &SimNode::drive_operator, this));
    services_.push_back(pn_.advertiseService("reset_to_start", &SimNode::reset_to_start, this));
    services_.push_back(pn_.advertiseService("stop_operator", &SimNode::stop_operator, this));
    publish_static();
    set_state("CMD_VEL");

    ros::AsyncSpinner spinner(2);  // callbacks and services while the main thread steps the world
    spinner.start();
    loop();
    spinner.stop();
    return 0;
  }

 private:
  using Req = rosmsg::Trigger::Request;
  using Res = rosmsg::Trigger::Response;

  void start_pose() {
    const Eigen::Vector2d p = path_.points.front();
    start_ = {std::isfinite(s_.start_x) ? s_.start_x : p.x(), std::isfinite(s_.start_y) ? s_.start_y : p.y(),
              std::isfinite(s_.start_yaw) ? s_.start_yaw : path_.heading_at(0.5)};
  }

  double ros_t(double sim_t) const { return sim_t + s_.epoch; }

  void loop() {
    auto wall_ref = std::chrono::steady_clock::now();
    double sim_ref = sim_->time();
    while (ros::ok()) {
      sim::Command cmd;
      {
        std::lock_guard<std::mutex> lock(m_);
        if (reset_requested_) {
          reset_requested_ = false;
          operator_.reset();
          sim_->teleport(start_[0], start_[1], start_[2]);
          odom_ = bag::TrackOdometry(config_.vehicle.track_width);  // teleported: odometry restarts
          set_state("CMD_VEL");
        }
        if (operator_requested_) {
          operator_requested_ = false;
          operator_ = std::make_unique<sim::Operator>(path_, config_.op, static_cast<std::uint64_t>(s_.seed));
          operator_t0_ = sim_->time();
          set_state("OPERATOR");
        }
        if (operator_) {
          const auto& v = sim_->vehicle();
          const bool timed_out = s_.operator_duration > 0 &&
                                 sim_->time() - operator_t0_ > s_.operator_duration + config_.op.start_delay;
          if (operator_->done() || timed_out) {
            operator_.reset();
            set_state("OPERATOR_DONE");
          } else {
            cmd = operator_->command(v.x, v.y, v.yaw, s_.step);
          }
        } else if (sim_->time() - cmd_time_ <= s_.cmd_timeout) {
          cmd = cmd_;  // a command older than ~cmd_timeout is no command: the robot stops (a lost teleop link)
        }
      }
      sim::StepOutput out = sim_->step(s_.step, cmd);
      sim_time_ = sim_->time();
      publish(out);
      if (s_.rate > 0) {
        const auto target = wall_ref + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                           std::chrono::duration<double>((sim_->time() - sim_ref) / s_.rate));
        const auto now = std::chrono::steady_clock::now();
        if (target > now) {
          std::this_thread::sleep_until(target);
        } else if (now - target > std::chrono::milliseconds(200)) {
          // Behind (a lock-step wait): re-base instead of racing to catch up.
          wall_ref = now;
          sim_ref = sim_->time();
        }
      }
    }
  }

  void publish(sim::StepOutput& out) {
    rosmsg::Clock clock;
    clock.clock = rosmsg::to_ros_time(ros_t(sim_->time()), "clock");
    clock_pub_.publish(clock);
    // Wheels before the IMU samples of the same time (the prior takes the newest wheel sample at or before
    // each IMU sample; separate topics do not guarantee it, but publishing in time order helps).
    std::size_t w = 0;
    for (const auto& imu : out.imu) {
      while (w < out.wheels.size() && out.wheels[w].t <= imu.t) publish_wheels(out.wheels[w++]);
      rosmsg::Imu m;
      m.header.stamp = rosmsg::to_ros_time(ros_t(imu.t), "imu");
      m.header.frame_id = "imu";
      m.orientation.w = 1;
      m.orientation_covariance[0] = -1;  // no orientation estimate
      m.angular_velocity.x = imu.gyro.x();
      m.angular_velocity.y = imu.gyro.y();
      m.angular_velocity.z = imu.gyro.z();
      m.linear_acceleration.x = imu.accel.x();
      m.linear_acceleration.y = imu.accel.y();
      m.linear_acceleration.z = imu.accel.z();
      imu_pub_.publish(m);
    }
    while (w < out.wheels.size()) publish_wheels(out.wheels[w++]);
    for (const auto& g : out.truth) {
      rosmsg::Odometry o;
      o.header.stamp = rosmsg::to_ros_time(ros_t(g.t), "ground truth");
      o.header.frame_id = s_.world_frame;
      o.child_frame_id = s_.robot_frame;
      rosmsg::set_pose(o.pose.pose, g.pose);
      o.twist.twist.linear.x = g.v;
      o.twist.twist.linear.y = g.v_lateral;
      o.twist.twist.angular.z = g.omega;
      truth_pub_.publish(o);
    }
    for (auto& sweep : out.sweeps) {
      sweep.stamp = ros_t(sweep.stamp);
      sweep.frame = "lidar";
      wait_for_ack();
      points_pub_.publish(rosmsg::to_point_cloud2(sweep, "lidar/points"));
      std::lock_guard<std::mutex> lock(m_);
      last_sweep_ = sweep.stamp;
    }
    for (const auto& e : out.events) ROS_WARN("wiln_sim: %s at t = %.2f s: %s", e.kind.c_str(), e.t, e.detail.c_str());
  }

  void publish_wheels(const sim::WheelSample& wh) {
    // As a diff-drive controller publishes it: planar dead reckoning of the track speeds.
    const Isometry3 T = odom_.add(wh.t, wh.left, wh.right);
    rosmsg::Odometry o;
    o.header.stamp = rosmsg::to_ros_time(ros_t(wh.t), "wheel_odom");
    o.header.frame_id = s_.odom_frame;
    o.child_frame_id = s_.robot_frame;
    rosmsg::set_pose(o.pose.pose, T);
    o.twist.twist.linear.x = odom_.v();
    o.twist.twist.angular.z = odom_.omega();
    wheel_pub_.publish(o);
    rosmsg::TFMessage tf;
    rosmsg::TransformStamped ts;
    ts.header = o.header;
    ts.child_frame_id = s_.robot_frame;
    rosmsg::set_transform(ts.transform, T);
    tf.transforms.push_back(ts);
    tf_pub_.publish(tf);
  }

  void publish_static() {
    rosmsg::TFMessage tf;
    auto add = [&](const char* child, const Isometry3& T) {
      rosmsg::TransformStamped ts;
      ts.header.stamp = rosmsg::to_ros_time(ros_t(0) + 1e-3, "tf_static");
      ts.header.frame_id = s_.robot_frame;
      ts.child_frame_id = child;
      rosmsg::set_transform(ts.transform, T);
      tf.transforms.push_back(ts);
    };
    add("lidar", sim_->lidar().extrinsic());
    add("imu", sim_->imu_extrinsic());
    tf_static_pub_.publish(tf);
  }

  void wait_for_ack() {
    if (s_.sync_topic.empty()) return;
    std::unique_lock<std::mutex> lock(m_);
    if (last_sweep_ < 0 || sync_lost_) return;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                                std::chrono::duration<double>(s_.sync_timeout));
    const auto done = [&] { return acked_ >= last_sweep_ - 1e-6 || !ros::ok(); };
    // In slices of 0.1 s: a shutdown (SIGINT) does not notify cv_, and must not wait out the whole timeout.
    bool ok = done();
    while (!ok && std::chrono::steady_clock::now() < deadline)
      ok = cv_.wait_until(lock, std::min(deadline, std::chrono::steady_clock::now() + std::chrono::milliseconds(100)), done);
    if (!ok) {
      sync_lost_ = true;
      ROS_WARN("wiln_sim: no acknowledgement of the sweep at %.3f on %s within %.1f s; running on without lock-step "
               "until one comes", last_sweep_, s_.sync_topic.c_str(), s_.sync_timeout);
    }
  }

  void on_sync(const boost::shared_ptr<const rosmsg::DiagnosticArray>& m) {
    std::lock_guard<std::mutex> lock(m_);
    acked_ = std::max(acked_, rosmsg::seconds(m->header.stamp));
    sync_lost_ = false;
    cv_.notify_all();
  }

  void on_cmd(const boost::shared_ptr<const rosmsg::Twist>& m) {
    std::lock_guard<std::mutex> lock(m_);
    if (!std::isfinite(m->linear.x) || !std::isfinite(m->angular.z)) return;
    cmd_ = {m->linear.x, m->angular.z};
    cmd_time_ = sim_time_.load();
  }

  bool drive_operator(Req&, Res& res) {
    std::lock_guard<std::mutex> lock(m_);
    operator_requested_ = true;
    res.success = true;
    res.message = "the scripted operator drives path " + s_.path +
                  (s_.operator_duration > 0 ? " for " + std::to_string(s_.operator_duration) + " s" : "");
    return true;
  }
  bool stop_operator(Req&, Res& res) {
    std::lock_guard<std::mutex> lock(m_);
    operator_.reset();
    set_state("OPERATOR_DONE");
    res.success = true;
    res.message = "operator stopped";
    return true;
  }
  bool reset_to_start(Req&, Res& res) {
    std::lock_guard<std::mutex> lock(m_);
    reset_requested_ = true;
    res.success = true;
    res.message = "the robot is put back at the path's start (at rest)";
    return true;
  }

  void set_state(const std::string& s) {
    state_pub_.publish(string_msg(s));
    ROS_INFO("wiln_sim: %s", s.c_str());
  }

  Settings s_;
  sim::SimConfig config_;
  std::unique_ptr<sim::Simulator> sim_;
  sim::Path path_;
  std::array<double, 3> start_{};
  ros::NodeHandle nh_, pn_{"~"};
  ros::Publisher clock_pub_, points_pub_, imu_pub_, wheel_pub_, truth_pub_, tf_pub_, tf_static_pub_, state_pub_;
  ros::Subscriber cmd_sub_, sync_sub_;
  std::vector<ros::ServiceServer> services_;

  std::mutex m_;
  std::condition_variable cv_;
  sim::Command cmd_;
  double cmd_time_ = -1e300, acked_ = -1e300, last_sweep_ = -1;
  bool sync_lost_ = false, reset_requested_ = false, operator_requested_ = false;
  std::unique_ptr<sim::Operator> operator_;
  double operator_t0_ = 0;
  std::atomic<double> sim_time_{0};
  bag::TrackOdometry odom_;  // /wheel_odom as a diff-drive controller publishes it
};

}  // namespace
}  // namespace wiln::ros_nodes

int main(int argc, char** argv) {
  using namespace wiln::ros_nodes;
  ros::init(argc, argv, kNode);
  ros::NodeHandle nh;
  Settings s;
  wiln::sim::SimConfig config;
  configure_node(
      kNode, {"sim"},
      [&](Params& p) {
        s.config = p.get_string("config", "");
        s.world = p.get_string("world", "");
        s.world_seed = p.get_int("world_seed", 3, 0, 1 << 30);
        s.seed = p.get_int("seed", 1, 0, 1 << 30);
        s.path = p.get_string("path", "C");
        if (s.path != "A" && s.path != "B" && s.path != "C") throw wiln::Error("parameter ~path must be A, B or C");
        s.rate = p.get_double("rate", 1.0, 0.0, 100.0);
        s.epoch = p.get_double("epoch", 1e9, 1.0, 4e9);
        s.step = p.get_double("step", 0.05, 0.01, 1.0);
        s.cmd_timeout = p.get_double("cmd_timeout", 0.5, 0.0, 60.0);
        s.sync_topic = p.get_string("sync_topic", "");
        s.sync_timeout = p.get_double("sync_timeout", 5.0, 0.01, 600.0);
        s.operator_duration = p.get_double("operator_duration", 0.0, 0.0, 1e6);
        s.start_x = p.get_double("start_x", NAN, -1e6, 1e6);
        s.start_y = p.get_double("start_y", NAN, -1e6, 1e6);
        s.start_yaw = p.get_double("start_yaw", NAN, -10, 10);
        s.robot_frame = p.get_string("robot_frame", "base_link");
        s.odom_frame = p.get_string("odom_frame", "odom");
        s.world_frame = p.get_string("world_frame", "world");
        return s.config;
      },
      [&](const YAML::Node& root, const std::string&, const std::string&) {
        config = wiln::sim::read_sim_config(wiln::config::Section(root, "").child("sim"));
      });
  SimNode node(s, config);
  return node.run();
}

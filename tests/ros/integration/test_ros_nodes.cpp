// The ROS nodes end to end (issue 7, "an integration test in CI"): rosmaster --core on 127.0.0.1 in a temporary
// ROS_HOME, then wiln_sim + wiln_mapper + wiln_path_follower as separate processes. Through the services, a
// short stretch of path C is taught (the simulator's scripted operator drives it while wiln_mapper records),
// saved, loaded again, and repeated by wiln_path_follower; the repeat's true path (the simulator's ground truth)
// is compared with the teach's true path; midway, the mapper is stalled (SIGSTOP) and the follower's watchdog must
// stop the robot, which resumes when the mapper does. Every process is started by fork/exec and stopped by its PID with
// SIGINT (SIGKILL after a grace period), on success and on failure alike; the test asserts each one exited.
//
// Cost on CI (2 cores): a reduced lidar (azimuth step 0.8° instead of 0.2°: 450 columns, 14 400 rays per
// sweep) and a short path (operator_duration seconds of driving), so that the whole test stays well under
// 3 minutes. The simulator runs in lock-step with the mapper (~sync_topic) at a real-time factor of 1.
#include <gtest/gtest.h>
#include <signal.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <ros/ros.h>

#include "wiln/core/point_cloud.hpp"
#include "wiln/ros/convert.hpp"
#include "wiln/ros/node_msgs.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

constexpr double kOperatorDuration = 14.0;  // s of scripted driving after the operator's 2 s start delay

// Children started by this test, stopped by PID in the destructor whatever happens.
class Processes {
 public:
  ~Processes() { stop_all(); }
  pid_t start(const std::string& name, const std::vector<std::string>& argv, const fs::path& log) {
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
      }
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      std::perror("execvp");
      ::_exit(127);
    }
    procs_.push_back({name, pid, false, 0});
    return pid;
  }
  // SIGINT (roscpp and rosmaster shut down cleanly on it), SIGKILL after `grace`. Returns false if it had to kill.
  bool stop(pid_t pid, std::chrono::milliseconds grace = 10s) {
    for (auto& p : procs_) {
      if (p.pid != pid || p.reaped) continue;
      ::kill(p.pid, SIGINT);
      const auto deadline = std::chrono::steady_clock::now() + grace;
      while (std::chrono::steady_clock::now() < deadline) {
        if (::waitpid(p.pid, &p.status, WNOHANG) == p.pid) {
          p.reaped = true;
          return true;
        }
        std::this_thread::sleep_for(20ms);
      }
      ::kill(p.pid, SIGKILL);
      ::waitpid(p.pid, &p.status, 0);
      p.reaped = true;
      std::fprintf(stderr, "[ warning ] %s (pid %d) ignored SIGINT for %lld ms: killed\n", p.name.c_str(), p.pid,
                   static_cast<long long>(grace.count()));
      return false;
    }
    return true;
  }
  void stop_all() {
    for (auto it = procs_.rbegin(); it != procs_.rend(); ++it)
      if (!it->reaped) stop(it->pid);
  }
  bool running(pid_t pid) {
    for (auto& p : procs_)
      if (p.pid == pid && !p.reaped) {
        if (::waitpid(pid, &p.status, WNOHANG) == pid) {
          p.reaped = true;
          return false;
        }
        return true;
      }
    return false;
  }
  std::string describe(pid_t pid) const {
    for (const auto& p : procs_)
      if (p.pid == pid) {
        if (!p.reaped) return p.name + " still running";
        if (WIFEXITED(p.status)) return p.name + " exited with status " + std::to_string(WEXITSTATUS(p.status));
        if (WIFSIGNALED(p.status)) return p.name + " ended by signal " + std::to_string(WTERMSIG(p.status));
      }
    return "unknown";
  }
  // Normal exit (status 0) or the SIGINT we sent.
  bool exited_cleanly(pid_t pid) const {
    for (const auto& p : procs_)
      if (p.pid == pid && p.reaped)
        return (WIFEXITED(p.status) && WEXITSTATUS(p.status) == 0) || (WIFSIGNALED(p.status) && WTERMSIG(p.status) == SIGINT);
    return false;
  }

 private:
  struct P {
    std::string name;
    pid_t pid;
    bool reaped;
    int status;
  };
  std::vector<P> procs_;
};

struct Observed {
  std::mutex m;
  std::string status, sim_state, follower_state;
  std::vector<std::string> statuses, follower_states;
  enum Phase { None, Teach, Repeat };
  Phase phase = None;
  std::vector<Eigen::Vector2d> teach, repeat;
  Eigen::Vector2d last = Eigen::Vector2d::Zero();
  double speed = 0;
  double clock = 0;
  std::vector<std::string> problems;  // mapper diagnostics of level WARN or ERROR
};

// Distance from p to the polyline.
double distance_to(const std::vector<Eigen::Vector2d>& line, const Eigen::Vector2d& p) {
  double best = 1e300;
  for (std::size_t i = 1; i < line.size(); ++i) {
    const Eigen::Vector2d a = line[i - 1], d = line[i] - a;
    const double u = d.squaredNorm() > 0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (a + u * d - p).norm());
  }
  return best;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

std::string tail(const fs::path& log, std::size_t n = 2500) {
  std::ifstream f(log);
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return s.size() > n ? s.substr(s.size() - n) : s;
}

}  // namespace

TEST(RosNodes, TeachThroughServicesThenRepeatAgainstGroundTruth) {
  const auto wall0 = std::chrono::steady_clock::now();
  const fs::path dir = fs::temp_directory_path() / ("wiln_ros_nodes_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "log");
  // A port of our own: other test runs (or a developer's roscore on 11311) may share the machine.
  const int port = 20000 + ::getpid() % 20000;
  const std::string master = "http://127.0.0.1:" + std::to_string(port);
  ::setenv("ROS_MASTER_URI", master.c_str(), 1);
  ::setenv("ROS_IP", "127.0.0.1", 1);
  ::unsetenv("ROS_HOSTNAME");
  ::setenv("ROS_HOME", dir.c_str(), 1);
  ::setenv("ROS_LOG_DIR", (dir / "log").c_str(), 1);

  Processes procs;
  const pid_t master_pid = procs.start("rosmaster", {"rosmaster", "--core", "-p", std::to_string(port)}, dir / "rosmaster.log");

  int argc = 1;
  char name[] = "wiln_ros_nodes_test";
  char* argv[] = {name, nullptr};
  ros::init(argc, argv, "wiln_ros_nodes_test", ros::init_options::NoSigintHandler);
  {
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (!ros::master::check()) {
      ASSERT_TRUE(procs.running(master_pid)) << "rosmaster died:\n" << tail(dir / "rosmaster.log");
      ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "rosmaster did not come up";
      std::this_thread::sleep_for(100ms);
    }
  }
  const double master_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  // Parameters (the nodes read their private ones at start-up and exit non-zero on a bad one).
  ros::param::set("/use_sim_time", true);
  ros::param::set("/wiln_sim/world_seed", 3);
  ros::param::set("/wiln_sim/path", std::string("C"));
  ros::param::set("/wiln_sim/rate", 1.0);
  ros::param::set("/wiln_sim/sync_topic", std::string("/diagnostics"));
  ros::param::set("/wiln_sim/operator_duration", kOperatorDuration);
  ros::param::set("/wiln_sim/sim/lidar/azimuth_step_deg", 0.8);
  ros::param::set("/wiln_sim/sim/gnss/enabled", false);
  ros::param::set("/wiln_mapper/db", (dir / "maps.db").string());
  ros::param::set("/wiln_mapper/map_name", std::string("ros-C"));
  {
    // The simulated robot's extrinsics (config/sim.yaml: lidar on the front mast, IMU at 0.4 m).
    XmlRpc::XmlRpcValue lidar, imu;
    const double l[] = {0.75, 0, 1.15, 0, 0, 0}, i[] = {0, 0, 0.4, 0, 0, 0};
    lidar.setSize(6);
    imu.setSize(6);
    for (int k = 0; k < 6; ++k) lidar[k] = l[k], imu[k] = i[k];
    ros::param::set("/wiln_mapper/prior/extrinsics/robot_to_lidar", lidar);
    ros::param::set("/wiln_mapper/prior/extrinsics/robot_to_imu", imu);
    ros::param::set("/wiln_mapper/prior/odometry/track_width", 1.24);
  }

  // A bad parameter is an error naming it and a non-zero exit, not a node running on garbage. (Own node
  // names, so that their private parameters do not reach the real nodes started below.)
  auto expect_rejected = [&](const std::string& name, std::vector<std::string> args, const std::string& needle) {
    const fs::path log = dir / (name + ".log");
    args.push_back("__name:=" + name);
    const pid_t pid = procs.start(name, args, log);
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (procs.running(pid) && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(20ms);
    EXPECT_FALSE(procs.running(pid)) << name << " kept running with a bad parameter";
    procs.stop(pid);
    EXPECT_NE(procs.describe(pid).find("exited with status 2"), std::string::npos) << procs.describe(pid);
    EXPECT_NE(tail(log).find(needle), std::string::npos) << tail(log);
  };
  expect_rejected("bad_mapper", {WILN_MAPPER_BINARY, "_map_nmae:=A"}, "unknown parameter ~map_nmae");
  expect_rejected("bad_follower", {WILN_FOLLOWER_BINARY, "_path_following/k:=fast"}, "path_following.k");
  expect_rejected("bad_sim", {WILN_SIM_BINARY, "_rate:=fast"}, "~rate must be a number");

  ros::NodeHandle nh;
  Observed obs;
  using History = std::vector<std::string> Observed::*;
  auto on_string = [&](std::string Observed::*field, History history) {
    return boost::function<void(const boost::shared_ptr<const wiln::rosmsg::String>&)>(
        [&obs, field, history](const boost::shared_ptr<const wiln::rosmsg::String>& m) {
          std::lock_guard<std::mutex> lock(obs.m);
          obs.*field = m->data;
          if (history) (obs.*history).push_back(m->data);
        });
  };
  auto status_sub =
      nh.subscribe<wiln::rosmsg::String>("/status", 20, on_string(&Observed::status, &Observed::statuses));
  auto sim_sub = nh.subscribe<wiln::rosmsg::String>("/wiln_sim/state", 20, on_string(&Observed::sim_state, nullptr));
  auto follower_sub = nh.subscribe<wiln::rosmsg::String>(
      "/path_follower_state", 20, on_string(&Observed::follower_state, &Observed::follower_states));
  auto truth_sub = nh.subscribe<wiln::rosmsg::Odometry>(
      "/ground_truth/odom", 500,
      boost::function<void(const boost::shared_ptr<const wiln::rosmsg::Odometry>&)>(
          [&obs](const boost::shared_ptr<const wiln::rosmsg::Odometry>& m) {
            std::lock_guard<std::mutex> lock(obs.m);
            const Eigen::Vector2d p(m->pose.pose.position.x, m->pose.pose.position.y);
            obs.last = p;
            obs.speed = std::abs(m->twist.twist.linear.x);
            if (obs.phase == Observed::Teach) obs.teach.push_back(p);
            if (obs.phase == Observed::Repeat) obs.repeat.push_back(p);
          }));
  auto diag_sub = nh.subscribe<wiln::rosmsg::DiagnosticArray>(
      "/diagnostics", 100,
      boost::function<void(const boost::shared_ptr<const wiln::rosmsg::DiagnosticArray>&)>(
          [&obs](const boost::shared_ptr<const wiln::rosmsg::DiagnosticArray>& m) {
            std::lock_guard<std::mutex> lock(obs.m);
            for (const auto& st : m->status)
              if (st.level != wiln::rosmsg::DiagnosticStatus::OK) obs.problems.push_back(st.message);
          }));
  auto clock_sub = nh.subscribe<wiln::rosmsg::Clock>(
      "/clock", 10,
      boost::function<void(const boost::shared_ptr<const wiln::rosmsg::Clock>&)>(
          [&obs](const boost::shared_ptr<const wiln::rosmsg::Clock>& m) {
            std::lock_guard<std::mutex> lock(obs.m);
            obs.clock = wiln::rosmsg::seconds(m->clock);
          }));
  // Bad sweeps injected on the lidar topic (below): the mapper must report them and go on.
  auto bad_points = nh.advertise<wiln::rosmsg::PointCloud2>("/lidar/points", 2);
  ros::AsyncSpinner spinner(1);
  spinner.start();

  const pid_t sim_pid = procs.start("wiln_sim", {WILN_SIM_BINARY}, dir / "wiln_sim.log");
  const pid_t mapper_pid = procs.start(
      "wiln_mapper", {WILN_MAPPER_BINARY, "points:=/lidar/points", "imu:=/imu/data"}, dir / "wiln_mapper.log");
  const pid_t follower_pid = procs.start("wiln_path_follower", {WILN_FOLLOWER_BINARY}, dir / "wiln_path_follower.log");
  auto logs = [&] {
    return "--- wiln_sim:\n" + tail(dir / "wiln_sim.log") + "\n--- wiln_mapper:\n" + tail(dir / "wiln_mapper.log") +
           "\n--- wiln_path_follower:\n" + tail(dir / "wiln_path_follower.log");
  };
  auto alive = [&] {
    for (pid_t p : {sim_pid, mapper_pid, follower_pid})
      if (!procs.running(p)) return false;
    return true;
  };
  auto call = [&](const std::string& service) {
    wiln::rosmsg::Trigger srv;
    EXPECT_TRUE(ros::service::waitForService(service, 60000)) << service << " never appeared\n" << logs();
    const bool ok = ros::service::call(service, srv);
    std::printf("[ service  ] %s -> %s: %s\n", service.c_str(), ok && srv.response.success ? "ok" : "FAILED",
                srv.response.message.c_str());
    return ok && srv.response.success;
  };
  // Waits (wall clock) for a condition on the observed state; false on timeout or a node's death.
  auto wait_for = [&](const std::string& what, std::chrono::seconds timeout, const std::function<bool()>& cond) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      {
        std::lock_guard<std::mutex> lock(obs.m);
        if (cond()) return true;
      }
      if (!alive()) {
        ADD_FAILURE() << "a node died while waiting for " << what << "\n" << logs();
        return false;
      }
      std::this_thread::sleep_for(50ms);
    }
    std::lock_guard<std::mutex> lock(obs.m);
    std::string problems;
    for (std::size_t i = obs.problems.size() > 8 ? obs.problems.size() - 8 : 0; i < obs.problems.size(); ++i)
      problems += "  " + obs.problems[i] + "\n";
    ADD_FAILURE() << "timeout waiting for " << what << " (status '" << obs.status << "', sim '" << obs.sim_state
                  << "', follower '" << obs.follower_state << "')\nlast problems on /diagnostics (of "
                  << obs.problems.size() << "):\n" << problems << logs();
    return false;
  };
  auto starts = [](const std::string& s, const char* p) { return s.rfind(p, 0) == 0; };

  bool ok = true;
  // ---- teach ----
  ok = ok && call("/start_recording");
  ok = ok && wait_for("TEACHING", 60s, [&] { return obs.status == "TEACHING"; });
  if (ok) {
    std::lock_guard<std::mutex> lock(obs.m);
    obs.phase = Observed::Teach;
  }
  if (ok) {
    // A PointCloud2 with a zero stamp while teaching (a nodelet that does not copy the header): reported, and the
    // teach goes on (before, the exception left the callback and roscpp ended the mapper with the unsaved cells).
    std::size_t before;
    {
      std::lock_guard<std::mutex> lock(obs.m);
      before = obs.problems.size();
    }
    wiln::PointCloud c(3);
    c.points() << 5, 6, 7, 0, 1, 2, 0, 0, 0;
    c.stamp = 1.0;
    c.frame = "lidar";
    auto m = wiln::rosmsg::to_point_cloud2(c, "test cloud");
    m.header.stamp = ros::Time();
    bad_points.publish(m);
    ok = wait_for("the mapper to report the zero stamp", 20s, [&] {
      for (std::size_t i = before; i < obs.problems.size(); ++i)
        if (obs.problems[i].find("header stamp is 0") != std::string::npos) return true;
      return false;
    });
    EXPECT_TRUE(procs.running(mapper_pid)) << logs();
    ok = ok && wait_for("still TEACHING", 10s, [&] { return obs.status == "TEACHING"; });
  }
  ok = ok && call("/wiln_sim/drive_operator");
  const auto teach0 = std::chrono::steady_clock::now();
  // Hang guards, not speed limits: the simulator waits for the mapper's acknowledgement of each sweep, so the
  // drive takes as long as the teach's map updates (≈ 45 s measured; several times that on a loaded machine).
  ok = ok && wait_for("the operator's drive", 300s, [&] { return obs.sim_state == "OPERATOR_DONE"; });
  ok = ok && wait_for("the robot to stop", 30s, [&] { return obs.speed < 0.02; });
  const double teach_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - teach0).count();
  {
    std::lock_guard<std::mutex> lock(obs.m);
    obs.phase = Observed::None;
  }
  ok = ok && call("/stop_recording");
  ok = ok && call("/save_map_traj");  // after stop_recording: reports the map already saved

  // ---- repeat from the start ----
  ok = ok && call("/wiln_sim/reset_to_start");
  if (ok) std::this_thread::sleep_for(1s);  // at rest again before the IMU attitude initialises
  ok = ok && call("/load_map_traj");
  ok = ok && wait_for("localized in the map", 60s, [&] { return obs.status.find("localized") != std::string::npos; });
  if (ok) {
    // While localized: a PointCloud2 without z (conversion error) and one whose points all lie beyond the
    // registration's 80 m radius filter (ICP gets an empty reading). Both must show up on /diagnostics as
    // problems, and the mapper must keep running and stay localized.
    std::size_t before;
    double clock;
    {
      std::lock_guard<std::mutex> lock(obs.m);
      before = obs.problems.size();
      clock = obs.clock;
    }
    auto cloud = [&](bool with_z) {
      wiln::PointCloud c(3);
      c.points() << 500, 510, 520, 0, 5, -5, 1, 2, 3;
      c.stamp = clock - 0.3;
      c.frame = "lidar";
      auto m = wiln::rosmsg::to_point_cloud2(c, "test cloud");
      if (!with_z) {
        m.fields.erase(m.fields.begin() + 2);
      }
      return m;
    };
    bad_points.publish(cloud(false));
    std::this_thread::sleep_for(200ms);
    bad_points.publish(cloud(true));
    ok = wait_for("the mapper to report both bad sweeps", 20s, [&] { return obs.problems.size() >= before + 2; });
    {
      std::lock_guard<std::mutex> lock(obs.m);
      for (std::size_t i = before; i < obs.problems.size(); ++i)
        std::printf("[ reported ] bad sweep: %s\n", obs.problems[i].c_str());
    }
    ok = ok && wait_for("still localized", 10s, [&] { return obs.status.find("localized") != std::string::npos; });
    EXPECT_TRUE(procs.running(mapper_pid));
  }
  if (ok) {
    std::lock_guard<std::mutex> lock(obs.m);
    obs.phase = Observed::Repeat;
  }
  const auto repeat0 = std::chrono::steady_clock::now();
  ok = ok && call("/play_line");
  if (ok) {
    // The mapper stalls mid-repeat (SIGSTOP: no pose, no icp_odom, no acknowledgement). The follower's watchdog
    // must stop the robot on its own (no callback of its runs without poses), and the repeat must resume once
    // the mapper does.
    ok = wait_for("repeating at speed", 120s, [&] { return obs.status == "REPEATING" && obs.speed > 0.5; });
    if (ok) {
      ::kill(mapper_pid, SIGSTOP);
      std::printf("[ stalled  ] wiln_mapper stopped (SIGSTOP)\n");
      ok = wait_for("the watchdog to stop the robot", 60s, [&] {
        return starts(obs.follower_state, "STOPPED: no pose from the mapper") && obs.speed < 0.02;
      });
      {
        std::lock_guard<std::mutex> lock(obs.m);
        std::printf("[ stalled  ] follower: '%s', robot speed %.3f m/s\n", obs.follower_state.c_str(), obs.speed);
      }
      std::size_t states_before = 0;
      {
        std::lock_guard<std::mutex> lock(obs.m);
        states_before = obs.follower_states.size();
      }
      ::kill(mapper_pid, SIGCONT);
      ok = ok && wait_for("the repeat to resume", 120s, [&] { return obs.follower_state == "REPEATING" && obs.speed > 0.3; });
      {
        // What the follower went through on the way back (a backlog of old poses stops it too: max_pose_age).
        std::lock_guard<std::mutex> lock(obs.m);
        // When the stopped mapper's socket kept IMU messages of the stall's first moments, the resumed mapper
        // publishes poses of where the robot was then, which the follower refuses ("more than 0.50 s old").
        // Printed, not asserted: whether such a backlog forms depends on where the publisher dropped.
        for (std::size_t i = states_before; i < obs.follower_states.size(); ++i)
          std::printf("[ resumed  ] follower: '%s'\n", obs.follower_states[i].c_str());
      }
    }
  }
  ok = ok && wait_for("GOAL_REACHED", 300s, [&] { return obs.status == "GOAL_REACHED"; });
  const double repeat_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - repeat0).count();
  if (ok) call("/cancel_trajectory");  // after the goal: a no-op that must still answer
  {
    std::lock_guard<std::mutex> lock(obs.m);
    obs.phase = Observed::None;
  }

  // ---- stop every process by its PID; each must exit ----
  spinner.stop();
  for (pid_t p : {follower_pid, mapper_pid, sim_pid}) {
    EXPECT_TRUE(procs.stop(p)) << procs.describe(p);
    EXPECT_TRUE(procs.exited_cleanly(p)) << procs.describe(p) << "\n" << logs();
  }
  ros::shutdown();
  EXPECT_TRUE(procs.stop(master_pid)) << procs.describe(master_pid);
  EXPECT_TRUE(procs.exited_cleanly(master_pid)) << procs.describe(master_pid);
  ASSERT_TRUE(ok);

  // ---- the repeat against the teach, both from the simulator's ground truth ----
  std::lock_guard<std::mutex> lock(obs.m);
  ASSERT_GT(obs.teach.size(), 100u);
  ASSERT_GT(obs.repeat.size(), 100u);
  double taught = 0;
  for (std::size_t i = 1; i < obs.teach.size(); ++i) taught += (obs.teach[i] - obs.teach[i - 1]).norm();
  std::vector<Eigen::Vector2d> line{obs.teach.front()};
  for (const auto& p : obs.teach)
    if ((p - line.back()).norm() >= 0.05) line.push_back(p);
  std::vector<double> err;
  for (std::size_t i = 0; i < obs.repeat.size(); i += 5) err.push_back(distance_to(line, obs.repeat[i]));
  const double median = quantile(err, 0.5), p95 = quantile(err, 0.95), max = quantile(err, 1.0);
  const double end_error = (obs.repeat.back() - obs.teach.back()).norm();
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  std::printf("[ measured ] taught %.1f m (%.0f s wall); repeat true cross-track median %.3f m, p95 %.3f m, max "
              "%.3f m, end %.3f m from the taught end (%.0f s wall); rosmaster up in %.1f s; total %.0f s\n",
              taught, teach_wall, median, p95, max, end_error, repeat_wall, master_s, total);
  EXPECT_GT(taught, 12.0);
  // The closed loop in-process is held to median ≤ 0.10 m, max ≤ 1 m over 45 m (tests/closed_loop).
  // Measured 0.013 / 0.033 m median / max and 0.18 m at the end (the goal tolerance τ_g is 0.15 m); the
  // bounds leave about 4× margin for the scheduling noise of three processes on two cores.
  EXPECT_LE(median, 0.06);
  EXPECT_LE(max, 0.20);
  EXPECT_LE(end_error, 0.40);
  // No wall-time assertion (machines are shared and noisy): the waits above are hang guards, CTest's TIMEOUT the bound.
  bool saw_repeating = false;
  for (const auto& s : obs.statuses) saw_repeating = saw_repeating || s == "REPEATING";
  EXPECT_TRUE(saw_repeating);
  fs::remove_all(dir);
}

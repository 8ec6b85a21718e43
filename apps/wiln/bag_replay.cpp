#include "bag_replay.hpp"

#include <cstdio>
#include <deque>
#include <map>
#include <optional>
#include <set>

#include "wiln/core/error.hpp"

#ifdef WILN_HAVE_ROS
#include "wiln/bag/reader.hpp"
#endif

namespace wiln::cli {

#ifdef WILN_HAVE_ROS

namespace {

// T_from_to through the static transforms (each edge usable both ways), or nullopt.
std::optional<Isometry3> static_chain(const std::vector<bag::TransformSample>& tfs, const std::string& from,
                                      const std::string& to) {
  std::map<std::string, std::vector<std::pair<std::string, Isometry3>>> edges;
  for (const auto& t : tfs) {
    edges[t.parent].push_back({t.child, t.transform});
    edges[t.child].push_back({t.parent, t.transform.inverse()});
  }
  std::map<std::string, Isometry3> reached{{from, Isometry3::Identity()}};
  std::deque<std::string> queue{from};
  while (!queue.empty()) {
    const std::string f = queue.front();
    queue.pop_front();
    if (f == to) return reached.at(f);
    for (const auto& [child, T] : edges[f])
      if (!reached.count(child)) {
        reached[child] = reached.at(f) * T;
        queue.push_back(child);
      }
  }
  return std::nullopt;
}

bag::ReadOptions read_options(const BagReplayArgs& a) {
  bag::ReadOptions ro;
  ro.stamps = a.record_time ? bag::StampSource::Record : bag::StampSource::Header;
  ro.out_of_order = a.drop_out_of_order ? bag::OutOfOrder::Drop : bag::OutOfOrder::Error;
  return ro;
}

}  // namespace

BagReplayPlan plan_bag_replay(const BagReplayArgs& args, const teach_repeat::PipelineConfig& pipeline) {
  BagReplayPlan plan;
  plan.args = args;
  plan.pipeline = pipeline;
  bag::BagReader reader(args.bag);
  plan.duration = reader.info().duration();
  reader.require(args.points, "sensor_msgs/PointCloud2");
  reader.require(args.imu, "sensor_msgs/Imu");
  if (!args.odom.empty()) reader.require(args.odom, "nav_msgs/Odometry");
  if (args.truth == "auto") {
    const auto* t = reader.info().find("/ground_truth/odom");
    plan.truth_topic = t && t->type == "nav_msgs/Odometry" ? t->name : "";
  } else {
    plan.truth_topic = args.truth;
    if (!plan.truth_topic.empty()) reader.require(plan.truth_topic, "nav_msgs/Odometry");
  }
  if (!plan.truth_topic.empty()) plan.notes.push_back("ground truth from " + plan.truth_topic);
  if (args.odom.empty()) plan.notes.push_back("no wheel odometry: the prior integrates the IMU alone");

  std::vector<bag::TransformSample> statics;
  if (const auto* t = reader.info().find("/tf_static")) {
    bag::Subscriptions subs;
    subs.transforms[t->name] = [&](const bag::TransformSample& s) { statics.push_back(s); };
    reader.read(subs, read_options(args));
  }
  auto take = [&](const std::string& frame, Isometry3& target, const char* what) {
    if (const auto T = static_chain(statics, args.base_frame, frame)) {
      target = *T;
      plan.notes.push_back(std::string(what) + " extrinsic " + args.base_frame + " → " + frame + " from /tf_static");
    } else {
      plan.notes.push_back(std::string(what) + " extrinsic from the configuration (/tf_static has no " +
                           args.base_frame + " → " + frame + ")");
    }
  };
  take(args.lidar_frame, plan.pipeline.localizer.prior.robot_to_lidar, "lidar");
  take(args.imu_frame, plan.pipeline.localizer.prior.integrator.robot_to_imu, "IMU");
  return plan;
}

void replay_bag(const BagReplayPlan& plan, closed_loop::Replay& replay,
                const std::function<void(double, const std::string&)>& progress) {
  const auto& a = plan.args;
  bag::BagReader reader(a.bag);
  bag::Subscriptions subs;
  subs.clouds[a.points] = [&](PointCloud&& c) { replay.add_sweep(std::move(c)); };
  subs.imu[a.imu] = [&](const prior::ImuSample& s) { replay.add_imu(s); };
  if (!a.odom.empty())
    subs.odometry[a.odom] = [&](const bag::OdometrySample& o) { replay.add_body_velocity(bag::to_body_velocity(o)); };
  if (!plan.truth_topic.empty()) {
    auto& previous = subs.odometry[plan.truth_topic];
    auto truth = [&replay](const bag::OdometrySample& o) { replay.add_truth(o.t, o.pose); };
    if (plan.truth_topic == a.odom) {  // one topic, two uses
      previous = [&, truth](const bag::OdometrySample& o) {
        replay.add_body_velocity(bag::to_body_velocity(o));
        truth(o);
      };
    } else {
      previous = truth;
    }
  }
  bag::ReadOptions ro = read_options(a);
  ro.progress = [&](std::int64_t done, std::int64_t total) {
    if (progress)
      progress(total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 1.0,
               std::to_string(done) + "/" + std::to_string(total) + " messages");
  };
  for (const auto& [topic, st] : reader.read(subs, ro))
    if (st.dropped_invalid > 0)
      std::fprintf(stderr, "wiln: warning: bag: %lld messages on %s dropped%s%s\n",
                   static_cast<long long>(st.dropped_invalid), topic.c_str(), st.first_invalid.empty() ? "" : "; the first: ",
                   st.first_invalid.c_str());
}

#else

BagReplayPlan plan_bag_replay(const BagReplayArgs&, const teach_repeat::PipelineConfig&) {
  throw Error("--bag: this wiln was built without ROS support (the ROS 1 packages were not found when it was "
              "configured; run scripts/install-deps, then re-run CMake)");
}

void replay_bag(const BagReplayPlan&, closed_loop::Replay&, const std::function<void(double, const std::string&)>&) {
  throw Error("--bag: this wiln was built without ROS support");
}

#endif

}  // namespace wiln::cli

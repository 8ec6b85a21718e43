#pragma once
// `wiln teach --bag` and `wiln localize --bag` (issue 7): a recorded ROS 1 drive streamed through the replay
// (wiln/closed_loop/replay.hpp). Built with the ROS bag adapter; without it, plan_bag_replay() says so.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "wiln/closed_loop/replay.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

namespace wiln::cli {

struct BagReplayArgs {
  std::string bag;
  std::string points = "/lidar/points", imu = "/imu/data", odom = "/wheel_odom";
  std::string truth = "auto";  // nav_msgs/Odometry ground truth; "auto": /ground_truth/odom if the bag has it; "" none
  std::string base_frame = "base_link", lidar_frame = "lidar", imu_frame = "imu";
  bool record_time = false, drop_out_of_order = false;
};

struct BagReplayPlan {
  BagReplayArgs args;
  std::string truth_topic;            // resolved ("" none)
  teach_repeat::PipelineConfig pipeline;  // with the extrinsics found on tf_static
  std::vector<std::string> notes;     // what was found / assumed, for the user
  double duration = 0;                // s, the bag's span
};

// Checks the topics (they must exist with the right types) and takes the extrinsics from tf_static when the
// bag has base_frame → lidar_frame / imu_frame there (through any chain of static transforms); otherwise the
// configuration's values are kept and a note says so. Throws wiln::Error / wiln::FileError.
BagReplayPlan plan_bag_replay(const BagReplayArgs& args, const teach_repeat::PipelineConfig& pipeline);

// One pass over the bag into `replay` (it does not call finish()); progress in [0, 1].
void replay_bag(const BagReplayPlan& plan, closed_loop::Replay& replay,
                const std::function<void(double, const std::string&)>& progress);

}  // namespace wiln::cli

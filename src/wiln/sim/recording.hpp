#pragma once
// A simulated run on disk (`wiln sim drive --out RUN`), format "wiln-sim-run" version 1 (docs/sim.md):
//   manifest.yaml       what was run (world seed + hash, path, weather, days after, seeds, rates,
//                       extrinsics, counts, the effective sim config) and the column layout of each file
//   sweeps/NNNNNN.ply   one binary PLY per lidar sweep (x y z time ring intensity; lidar frame at firing time)
//   sweeps.csv          index,stamp,file,points          (stamp = sweep start, s)
//   lidar_poses.tum     stamp x y z qx qy qz qw          (ground truth world ← lidar at each stamp)
//   ground_truth.tum    t x y z qx qy qz qw              (world ← base_link at every physics step)
//   imu.csv             t,wx,wy,wz,ax,ay,az              (IMU frame, rad/s and m/s²)
//   wheels.csv          t,v_left,v_right                 (track speeds, m/s)
//   gnss.csv            t,x,y,z,sigma,satellites         (world frame)
//   events.csv          t,kind,detail                    (collisions = interventions)
//   movers.csv          stamp,id,kind,x,y,z,yaw,length,width,height  (only with movers: boxes at each sweep stamp)
// A ROS 1 bag writer comes with the ROS issue; this layout needs nothing but a CSV and PLY reader.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "wiln/sim/simulator.hpp"

namespace wiln::sim {

inline constexpr int kRunFormatVersion = 1;

class RunRecorder {
 public:
  // Creates RUN (must not exist or be empty). Writes every `sweep_stride`-th sweep's PLY (all are indexed).
  RunRecorder(const std::filesystem::path& dir, bool write_sweeps = true, int sweep_stride = 1);
  void write(const StepOutput& out);
  // Writes manifest.yaml (call once at the end); `run_meta` goes into its `run:` mapping.
  void finish(const Simulator& sim, const std::map<std::string, std::string>& run_meta);
  std::int64_t sweeps() const { return n_sweeps_; }

 private:
  std::filesystem::path dir_;
  bool write_sweeps_;
  int stride_;
  std::ofstream sweeps_csv_, lidar_tum_, truth_tum_, imu_csv_, wheels_csv_, gnss_csv_, events_csv_;
  std::ofstream movers_csv_;  // opened on the first mover row (runs without movers have no movers.csv)
  std::int64_t n_sweeps_ = 0, n_points_ = 0, n_imu_ = 0, n_wheels_ = 0, n_gnss_ = 0, n_truth_ = 0, n_events_ = 0;
  std::int64_t n_movers_ = 0;
};

// "t x y z qx qy qz qw" (TUM trajectory format).
std::string tum_line(double t, const Isometry3& T);

}  // namespace wiln::sim

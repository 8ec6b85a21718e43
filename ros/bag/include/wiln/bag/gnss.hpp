#pragma once
// A trajectory (e.g. the wheel + IMU prior) against a GNSS track (sensor_msgs/NavSatFix), in local metres.
// The prior's yaw and origin are arbitrary (yaw 0 at the start, no magnetometer), so the trajectory is
// aligned to the GNSS track in the horizontal plane before errors are measured, two ways:
//   fit    the rigid 2-D transform (yaw + translation) minimising the squared horizontal error over the whole
//          track (Umeyama without scale): the trajectory's shape error, the optimistic number;
//   start  the start positions made to coincide and the yaw from the first `align_distance` metres of travel:
//          what a robot that only knew its initial heading would see, the drift number.
#include <vector>

#include "wiln/bag/reader.hpp"
#include "wiln/prior/trajectory_buffer.hpp"

namespace wiln::bag {

struct TrackErrors {
  double rms = 0, max = 0, final = 0;  // m, horizontal
};

struct TrackComparison {
  int matched = 0;           // fixes inside the trajectory's time span (and valid)
  double gnss_length = 0;    // m, horizontal length of the matched GNSS track
  double prior_length = 0;   // m, horizontal length of the trajectory at those times
  double duration = 0;       // s, matched span
  TrackErrors fit, start;
  double fit_yaw = 0;        // rad, yaw of the fit alignment
  // ENU of the matched fixes and the aligned (fit) trajectory positions, for plots.
  std::vector<Eigen::Vector2d> gnss, prior_fit;
};

struct CompareOptions {
  double align_distance = 20;  // m of GNSS travel used for the start alignment's yaw
};

// Throws wiln::Error when fewer than 3 valid fixes fall inside the trajectory.
TrackComparison compare_with_gnss(const prior::TrajectoryBuffer& trajectory, const std::vector<FixSample>& fixes,
                                  const CompareOptions& options = {});

}  // namespace wiln::bag

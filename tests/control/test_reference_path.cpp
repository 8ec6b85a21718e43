// ReferencePath: validation, planar projection x_2D, arc length, reversal, Frenet quantities and their signs,
// curvature (report §5.4), and the windowed projection on out-and-back paths (ALGORITHMS.md §8).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fixtures.hpp"
#include "test_support.hpp"
#include "wiln/control/reference_path.hpp"
#include "wiln/core/error.hpp"

using namespace wiln;
using namespace wiln::control;
using namespace wiln::control::test;

namespace {
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ReferencePath, RejectsBadTrajectoriesWithClearErrors) {
  EXPECT_NE(error_of([] { ReferencePath p(ReferenceTrajectory{}); }).find("empty"), std::string::npos);
  EXPECT_NE(error_of([] { ReferencePath p(make_trajectory({{0, 0, 0}})); }).find("single pose"), std::string::npos);
  auto t = make_trajectory(line(0, 0, 0, 1.0));
  auto nan = t;
  nan[3].pose.translation().x() = std::nan("");
  EXPECT_NE(error_of([&] { ReferencePath p(nan); }).find("pose 3: non-finite"), std::string::npos);
  auto dir = t;
  dir[2].direction = 0;
  EXPECT_NE(error_of([&] { ReferencePath p(dir); }).find("direction is 0"), std::string::npos);
  auto seg = t;
  for (std::size_t i = 0; i < seg.size(); ++i) seg[i].segment = i < 5 ? 1 : 0;
  EXPECT_NE(error_of([&] { ReferencePath p(seg); }).find("must not decrease"), std::string::npos);
  auto flip = t;
  for (std::size_t i = 10; i < flip.size(); ++i) flip[i].direction = -1;
  EXPECT_NE(error_of([&] { ReferencePath p(flip); }).find("direction changes inside segment"), std::string::npos);
  EXPECT_NE(error_of([] { ReferencePath p(make_trajectory({{1, 2, 0}, {1, 2, 0}, {1, 2, 0}})); }).find("zero length"),
            std::string::npos);
  // Poses that move against their heading: tagged forwards, but the robot faces the other way.
  EXPECT_EQ(error_of([] { ReferencePath p(make_trajectory(line(0, 0, 0, 2.0), 1, 0)); }), "");
  auto wrong = make_trajectory(line(0, 0, 0, 2.0));
  for (auto& r : wrong) r.pose.linear() = from_xyz_rpy(0, 0, 0, 0, 0, kPi).linear();
  EXPECT_NE(error_of([&] { ReferencePath p(wrong); }).find("moves against its heading"), std::string::npos);
}

TEST(ReferencePath, PlanarProjectionArcLengthAndHeadings) {
  // A 3-D pose on a slope: x_2D keeps x, y and the heading of the robot's x axis.
  ReferenceTrajectory t = make_trajectory(line(0, 0, 0.3, 5.0));
  for (auto& r : t) r.pose = from_xyz_rpy(r.pose.translation().x(), r.pose.translation().y(), 2.0, 0.05, 0.2, 0.3);
  const ReferencePath p(t);
  EXPECT_NEAR(p.length(), 5.0, 1e-9);
  EXPECT_NEAR(p.poses()[7].yaw, 0.3, 1e-12);
  EXPECT_NEAR(p.poses()[7].heading, 0.3, 1e-12);
  EXPECT_EQ(p.segments().size(), 1u);

  // Backwards segment: the path heading is the robot yaw + π.
  const ReferencePath b(make_trajectory(line(0, 0, 0.3, 5.0), -1));
  EXPECT_NEAR(b.poses()[3].heading, 0.3, 1e-12);
  EXPECT_NEAR(std::abs(wrap_angle(b.poses()[3].yaw - 0.3)), kPi, 1e-12);
}

TEST(ReferencePath, FrenetSignsForwardAndBackward) {
  // Path along +x. A robot 0.4 m to the left (y > 0) has x_n = +0.4 whatever way it faces or drives.
  for (int dir : {1, -1}) {
    const ReferencePath p(make_trajectory(line(0, 0, 0, 10.0), dir));
    const Projection q = p.project_global({3.02, 0.4, 1.0}, 0.5);
    EXPECT_NEAR(q.x_n, 0.4, 1e-9) << dir;
    EXPECT_NEAR(q.x_t, 0.0, 1e-9);
    EXPECT_NEAR(q.s, 3.02, 1e-9);
    EXPECT_NEAR(q.cross_track, 0.4, 1e-9);
    EXPECT_NEAR(q.heading, 0.0, 1e-12);
    EXPECT_NEAR(p.remaining(q), 10.0 - 3.02, 1e-9);
  }
  // Before the start the projection clamps to the first pose and x_t < 0.
  const ReferencePath p(make_trajectory(line(0, 0, 0, 10.0)));
  const Projection q = p.project_global({-0.5, -0.2, 0}, 0.5);
  EXPECT_NEAR(q.x_t, -0.5, 1e-9);
  EXPECT_NEAR(q.x_n, -0.2, 1e-9);
  EXPECT_EQ(q.index, 0u);
}

// The tracking start at a given pose (a resume, an operator's reposition): its segment found, or kept when given;
// the pose clamped to the path and into the segment; the pose's arc length.
TEST(ReferencePath, AnchorAtAPose) {
  ReferenceTrajectory t = make_trajectory(line(0, 0, 0, 5.0), 1, 0);                 // poses 0..100, forwards
  append(t, make_trajectory(line(5.0, 0, kPi, 5.0), -1, 1, 20));  // then backwards to the start
  const ReferencePath p(t);
  ASSERT_EQ(p.segments().size(), 2u);
  const std::size_t b1 = p.segments()[1].begin;
  for (std::size_t i : {std::size_t{0}, std::size_t{37}, b1 - 1, b1, b1 + 12, p.size() - 1}) {
    const Projection a = p.anchor(i);
    EXPECT_EQ(a.segment, i < b1 ? 0u : 1u) << i;
    EXPECT_EQ(a.index, i);
    EXPECT_DOUBLE_EQ(a.s, p.poses()[i].s);
  }
  EXPECT_EQ(p.anchor(p.size() + 50).index, p.size() - 1);  // clamped to the path
  const Projection kept = p.anchor(b1 + 12, 0);           // segment given: clamped into it
  EXPECT_EQ(kept.segment, 0u);
  EXPECT_EQ(kept.index, b1 - 1);
}

TEST(ReferencePath, ReversedTurnsHeadingsByPiAndKeepsDrivingDirections) {
  ReferenceTrajectory t = make_trajectory(concat(line(0, 0, 0, 10.0), arc(10, 0, 0, 5, true, 5 * kPi / 2)));
  const double x_end = t.back().pose.translation().x(), y_end = t.back().pose.translation().y();
  append(t, make_trajectory(line(x_end, y_end, kPi / 2, 3.0), -1, 1, 100.0));
  const ReferencePath p(t);
  const ReferencePath r = p.reversed();
  ASSERT_EQ(r.size(), p.size());
  EXPECT_NEAR(r.length(), p.length(), 1e-9);
  ASSERT_EQ(r.segments().size(), 2u);
  // First segment of the reversed path = the taught backwards segment, still driven backwards.
  EXPECT_EQ(r.segments()[0].direction, -1);
  EXPECT_EQ(r.segments()[1].direction, 1);
  EXPECT_EQ(r.poses().front().segment, 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const PathPose& a = p.poses()[i];
    const PathPose& b = r.poses()[p.size() - 1 - i];
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.y, b.y);
    EXPECT_NEAR(std::abs(wrap_angle(a.yaw - b.yaw)), kPi, 1e-9);
    EXPECT_NEAR(std::abs(wrap_angle(a.heading - b.heading)), kPi, 1e-9);  // travel direction reversed
    EXPECT_NEAR(a.curvature, -b.curvature, 1e-6);                         // a left turn becomes a right turn
    if (i > 0) {
      EXPECT_GT(r.poses()[i].t, r.poses()[i - 1].t);
    }
  }
  // Reversing twice gives the path back.
  const ReferencePath rr = r.reversed();
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(wrap_angle(rr.poses()[i].yaw - p.poses()[i].yaw), 0, 1e-9);
}

// The closed loop reverses the teach's ground-truth trajectory for a repeat from the end with the same function
// the path uses (a 2-segment round trip once failed there: "segment id 0 follows 1").
TEST(ReferencePath, ReversedTrajectoryIsTheReversedPathsTrajectory) {
  ReferenceTrajectory t = make_trajectory(line(0, 0, 0, 10.0));
  append(t, make_trajectory(line(10, 0, 0, 3.0), -1, 1, 100.0));
  const ReferenceTrajectory r = reversed(t);
  ASSERT_EQ(r.size(), t.size());
  const ReferencePath path_reversed = ReferencePath(t).reversed();
  for (std::size_t i = 0; i < r.size(); ++i) {
    EXPECT_EQ(r[i].segment, path_reversed.trajectory()[i].segment);
    EXPECT_EQ(r[i].direction, t[t.size() - 1 - i].direction);
    EXPECT_EQ(r[i].t, path_reversed.trajectory()[i].t);
    EXPECT_TRUE(r[i].pose.isApprox(path_reversed.trajectory()[i].pose, 1e-12));
    if (i > 0) {
      EXPECT_GE(r[i].segment, r[i - 1].segment);
      EXPECT_GT(r[i].t, r[i - 1].t);
    }
  }
  EXPECT_NO_THROW(ReferencePath{r});
  EXPECT_TRUE(reversed(ReferenceTrajectory{}).empty());
}

TEST(ReferencePath, CurvatureFromTenNeighboursWithNoisyTeachPoses) {
  WILN_SEEDED_RNG();
  std::normal_distribution<double> yaw_noise(0.0, 0.005), pos_noise(0.0, 0.01);
  auto pts = concat(line(0, 0, 0, 20.0), arc(20, 0, 0, 10.0, true, 15.0));
  const double xe = pts.back().x, ye = pts.back().y, he = pts.back().heading;
  pts = concat(pts, arc(xe, ye, he, 5.0, false, 10.0));
  ReferenceTrajectory t = make_trajectory(pts);
  for (auto& r : t) {
    const double yaw = yaw_of(r.pose.linear()) + yaw_noise(rng);
    r.pose = from_xyz_rpy(r.pose.translation().x() + pos_noise(rng), r.pose.translation().y() + pos_noise(rng), 0, 0,
                          0, yaw);
  }
  const ReferencePath p(t);
  // Interior of each piece (away from the junctions, where the 11-pose window straddles two curvatures).
  auto mean_k = [&](double s0, double s1) {
    double sum = 0;
    int n = 0;
    for (const auto& q : p.poses())
      if (q.s > s0 && q.s < s1) {
        sum += q.curvature;
        ++n;
      }
    return sum / n;
  };
  const double L1 = 20.0, L2 = 35.0;
  // (The noisy path's arc length runs ~4 % long: σ²/d_ref². Margins of 2 m keep clear of the junctions.)
  EXPECT_NEAR(mean_k(2, L1 - 1), 0.0, 0.005);
  EXPECT_NEAR(mean_k(L1 + 2, L2 - 1), 0.1, 0.005);
  EXPECT_NEAR(mean_k(L2 + 3, p.length() - 1), -0.2, 0.006);
  for (const auto& q : p.poses()) EXPECT_TRUE(std::isfinite(q.curvature));
}

TEST(ReferencePath, DuplicatePosesGiveNoNaN) {
  auto pts = line(0, 0, 0, 2.0);
  std::vector<Sample2D> dup;
  for (const auto& q : pts) {
    dup.push_back(q);
    dup.push_back(q);  // every pose twice (a teach that stood still)
  }
  dup.insert(dup.end(), 5, pts.back());
  for (HeadingSource h : {HeadingSource::Pose, HeadingSource::Positions}) {
    const ReferencePath p(make_trajectory(dup), PathOptions{h, 10});
    for (const auto& q : p.poses()) {
      EXPECT_TRUE(std::isfinite(q.curvature));
      EXPECT_TRUE(std::isfinite(q.heading));
    }
    for (double x : {-1.0, 0.0, 0.5, 1.0, 2.0, 3.0}) {
      const Projection g = p.project_global({x, 0.3, 0}, 0.5);
      const Projection l = p.project_local({x, 0.3, 0}, g, 3.0, 1.0);
      for (double v : {g.s, g.x_n, g.x_t, g.heading, l.s, l.x_n, l.x_t, l.heading, l.cross_track})
        EXPECT_TRUE(std::isfinite(v)) << x;
      EXPECT_NEAR(g.x_n, 0.3, 1e-9);
    }
  }
}

TEST(ReferencePath, HeadingFromPositions) {
  // Orientation meaningless (identity), positions along a 45° line: θ_t from the chords.
  ReferenceTrajectory t = make_trajectory(line(0, 0, kPi / 4, 3.0));
  for (auto& r : t) r.pose.linear().setIdentity();
  const ReferencePath p(t, PathOptions{HeadingSource::Positions, 10});
  for (const auto& q : p.poses()) EXPECT_NEAR(q.heading, kPi / 4, 1e-9);
}

TEST(ReferencePath, GlobalProjectionJoinsAClosedLoopAtItsStart) {
  // One lap of a 10 m circle: start and end coincide. A robot slightly behind the start (closer to the last
  // edge than to the first pose) is joined at s ≈ 0, not at the goal.
  const ReferencePath p(make_trajectory(arc(0, 0, 0, 10.0, true, 2 * kPi * 10.0)));
  const Projection q = p.project_global({-0.04, 0.01, 0.0}, 0.5);
  EXPECT_LT(q.s, 0.1);
}

namespace {
// An out-and-back path in one segment: a random out leg, a U-turn of radius w/2 and the return leg w to its
// side (a road driven out and back). Returns the trajectory and the out leg's length.
std::pair<ReferenceTrajectory, double> out_and_back(std::mt19937_64& rng, double w) {
  std::uniform_real_distribution<double> len(20, 60), kap(-0.1, 0.1), piece(3, 10);
  const double L = len(rng);
  std::vector<Sample2D> out{{0, 0, 0}};
  while (true) {
    const Sample2D e = out.back();
    const double l = std::min(piece(rng), L - (out.size() - 1) * 0.05);
    if (l < 0.05) break;
    const double k = kap(rng);
    out = concat(out, std::abs(k) < 1e-3 ? line(e.x, e.y, e.heading, l) : arc(e.x, e.y, e.heading, 1 / std::abs(k), k > 0, l));
  }
  const Sample2D e = out.back();
  std::vector<Sample2D> all = concat(out, arc(e.x, e.y, e.heading, w / 2, true, kPi * w / 2, 0.02));
  std::vector<Sample2D> back;
  for (auto it = out.rbegin(); it != out.rend(); ++it) {
    // The out leg offset by w to its left (its normal), driven the other way.
    back.push_back({it->x - w * std::sin(it->heading), it->y + w * std::cos(it->heading), it->heading + kPi});
  }
  all = concat(all, back);
  return {make_trajectory(all), (out.size() - 1) * 0.05};
}
}  // namespace

TEST(ReferencePath, ProjectionNeverJumpsToTheReturnLegOfAnOutAndBack) {
  WILN_SEEDED_RNG();
  // Lateral noise (σ = 0.3 m) larger than the gap between the legs (0.2–1 m): the robot is often nearer the
  // other leg, which a whole-path search would take. The bounded window keeps the projection on the robot's
  // own leg except within its reach of the turnaround, where the two legs are a few metres of path apart.
  std::normal_distribution<double> lateral(0.0, 0.3), along(0.0, 0.05);
  std::uniform_real_distribution<double> step(0.05, 0.3), uni(0, 1), gap(0.2, 1.0);
  const double forward = 3.0, backward = 1.0;
  int nearer_other_leg = 0, after_turn = 0, captured = 0;
  for (int trial = 0; trial < 40; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const double w = gap(rng);
    const auto [traj, L] = out_and_back(rng, w);
    const ReferencePath p(traj);
    const double apex = L + kPi * w / 4;  // middle of the U-turn
    // A noisy localized robot moving along the whole path (out, around, back), with occasional ICP jumps of
    // 0.5 m forward (§6.1).
    double s_true = 0;
    Projection q = p.project_global({0, 0, 0}, 0.5);
    ASSERT_LT(q.s, 0.1);
    while (true) {
      s_true += step(rng) + (uni(rng) < 0.02 ? 0.5 : 0.0);
      if (s_true >= p.length() - 0.5) break;
      const auto it = std::lower_bound(p.poses().begin(), p.poses().end(), s_true,
                                       [](const PathPose& a, double s) { return a.s < s; });
      const PathPose& r = *it;
      const double n = lateral(rng), a = along(rng);
      nearer_other_leg += std::abs(n) > w / 2;
      const Pose2D robot{r.x + a * std::cos(r.heading) - n * std::sin(r.heading),
                         r.y + a * std::sin(r.heading) + n * std::cos(r.heading), r.heading};
      q = p.project_local(robot, q, forward, backward);
      // On the way out the return leg is never in the window (its place is ≥ 2·(apex − s) ahead): the projection
      // stays on the true leg.
      if (r.s < apex - (forward + 1.0)) {
        ASSERT_LT(std::abs(q.s - r.s), 1.0) << "true s " << r.s << " projected " << q.s << " (out leg " << L
                                            << " m, legs " << w << " m apart)";
        continue;
      }
      // Around the turn the window holds both legs, and a robot nearer the other leg than its own (noise of
      // 0.3 m against legs 0.2–1 m apart) is nearer the mirrored place across the turn (arc length 2·apex − s).
      // The heading gate leaves the other leg out wherever its direction of travel is more than 90° from the
      // robot's, so only within the U-turn (and a metre either side, where the noise reaches across it) can the
      // projection be off the robot's place, by less than 2 m. Without the gate it was taken to the mirror and
      // then followed the other leg (backwards, θ_e ≈ π: the follower would turn the robot round) on
      // ≈ 1–5 % of the steps after the turn.
      const bool own = std::abs(q.s - r.s) < 1.0;
      const bool in_turn = std::abs(r.s - apex) < kPi * w / 4 + 1.0;
      ASSERT_TRUE(own || (in_turn && std::abs(q.s - r.s) < 2.0))
          << "true s " << r.s << " projected " << q.s << " (apex " << apex << ", legs " << w << " m apart)";
      if (r.s > apex + forward + 1.0) {
        ++after_turn;
        captured += !own;
      }
    }
  }
  EXPECT_EQ(captured, 0) << captured << " of " << after_turn << " steps after the turn on the other leg";
  EXPECT_GT(after_turn, 1000);
  EXPECT_GT(nearer_other_leg, 1000);  // the situation the window is for did occur
}

// The heading gate prefers an edge the robot faces along only when it lies within a metre of the nearest: a
// robot facing back at the start of a segment that curves round within the window keeps its projection at the
// start (an unbounded gate pulled it onto the curve's far side, 1.3 m away, where the window then held it).
TEST(ReferencePath, HeadingGateNeverPullsTheProjectionFarFromTheRobot) {
  // 0.3 m straight, then a left turn of radius 0.8 m through 180°: headings 0 … π within 2.8 m of the start.
  const ReferencePath p(make_trajectory(concat(line(0, 0, 0, 0.3), arc(0.3, 0, 0, 0.8, true, kPi * 0.8))));
  const Projection start = p.project_global({0, 0, 0}, 0.5);
  ASSERT_LT(start.s, 1e-9);
  const Projection q = p.project_local({0.02, 0.01, kPi}, start, 3.0, 1.0);
  EXPECT_LT(q.s, 0.05);
  EXPECT_LT(q.cross_track, 0.02);
}

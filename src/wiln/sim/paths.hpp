#pragma once
// The path network of the report's Fig. 8 / §4.3: A (garage → cabin, ≈ 1.4 km cross-country ski trail,
// ≥ 4.5 m wide), B (garage → cabin, ≈ 1.5 km: A's first third, then a narrower foot trail through the
// swamp), C (garage → gazebo forest road, ≥ 9.1 m wide, driven as a ≈ 0.5 km round trip), plus the places
// along them (bridge over the river, swamp, trail junction).
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace wiln::sim {

enum class PathKind : std::uint8_t { SkiTrail, FootTrail, Road };
const char* path_kind_name(PathKind k);

// A polyline sampled every ≈ 1 m with a width at each vertex.
struct Path {
  std::string name;
  std::vector<Eigen::Vector2d> points;
  std::vector<double> widths;   // full width at each vertex, m
  std::vector<PathKind> kinds;  // surface kind at each vertex
  std::vector<double> s;        // arc length at each vertex

  double length() const { return s.empty() ? 0 : s.back(); }
  void finalize();  // recomputes s
  Eigen::Vector2d at(double arc) const;
  double heading_at(double arc) const;
  double width_at(double arc) const;
  // Signed curvature (1/m) from the heading change over ±`span` metres.
  double curvature_at(double arc, double span = 5.0) const;
  struct Nearest {
    double arc = 0;       // arc length of the closest point
    double distance = 0;  // unsigned distance to the centreline
    std::size_t segment = 0;
  };
  // Closest point; `hint` (a segment index) restricts the search to ±window segments when given.
  Nearest nearest(const Eigen::Vector2d& p, std::optional<std::size_t> hint = {}, std::size_t window = 50) const;
  Path reversed(const std::string& new_name) const;
};

struct Place {
  std::string name;  // garage, cabin, gazebo, bridge, swamp, junction
  Eigen::Vector2d position;
};

struct River {
  std::vector<Eigen::Vector2d> points;  // centreline
  double width = 8.0;                   // water surface width
  double depth = 2.0;                   // bank-to-water drop
};

struct PathNetwork {
  Path a, b, c;       // c is one way garage → gazebo; drive_path("C") is the round trip
  std::vector<Place> places;
  River river;
  double swamp_begin = 0, swamp_end = 0;  // arc range of the swamp on B
  double shared_length = 0;              // B follows A for its first `shared_length` metres

  const Place& place(const std::string& name) const;  // throws wiln::Error when unknown
  // "A", "B" or "C" (C as the round trip garage → gazebo → garage). Throws wiln::Error otherwise.
  Path drive_path(const std::string& name) const;
  std::vector<const Path*> all() const { return {&a, &b, &c}; }
  // Distance from p to the nearest path edge (negative inside a corridor), and that path's kind.
  struct Corridor {
    double edge_distance = 1e9;
    double centre_distance = 1e9;
    double arc = 0;  // arc length of the closest point on `path`
    PathKind kind = PathKind::SkiTrail;
    const Path* path = nullptr;
  };
  // Exact within kIndexReach of a path; farther points get edge_distance ≥ kIndexReach.
  Corridor corridor(const Eigen::Vector2d& p) const;
  static constexpr double kIndexReach = 100.0;

  void build_index();  // after editing the paths
  Eigen::Vector2d bbox_min = Eigen::Vector2d::Zero(), bbox_max = Eigen::Vector2d::Zero();

 private:
  // Bucket grid of (path, segment) pairs, each segment registered in every cell within kIndexReach.
  double cell_ = 25.0;
  int bx_ = 0, by_ = 0;
  std::vector<std::vector<std::pair<std::uint8_t, std::uint32_t>>> buckets_;
};

// Generates the network from a seed: hand-drawn skeletons (Fig. 8's layout) jittered by the seed, smoothed,
// then meandered until each path has its target length.
PathNetwork generate_paths(std::uint64_t seed);

}  // namespace wiln::sim

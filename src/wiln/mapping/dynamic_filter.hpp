#pragma once
// Dynamic-point filter (report §3.3 post filter 2; ALGORITHMS.md §4; Pomerleau et al. 2014): every map point
// within the sensor range carries a probability of being dynamic, updated by ray tracing against each new scan
// in the sensor frame. A scan beam that passes *through* the place of a map point (its hit lies farther) is
// evidence that the point was not there; a hit at the point is evidence that it is static. Points whose
// probability exceeds τ_d are removed from the map.
//
// The nearest scan point of a map point in (elevation, azimuth) comes from an angular grid of the scan (bins of
// β_h / 2: a query visits a handful of bins, O(1)); azimuth wraps at ±π (a map point at θ = π − 0.001 and a
// beam at −π + 0.001 are 0.002 rad apart — libnabo on raw angles, as norlab_icp_mapper does it, misses those).
// Whole blocks are skipped when no beam comes within 2β_h of them or when every beam near them stops in front
// of them (occluded: the update condition ‖q‖ + ε_D + ε_A‖q‖ ≥ ‖m‖ fails for all their points), using a
// max-pyramid of the scan's reach over the angular grid. The result is exactly the per-point rule.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "wiln/core/transform.hpp"
#include "wiln/mapping/local_map.hpp"
#include "wiln/mapping/mapping_config.hpp"

namespace wiln::mapping {

// atan2 to within 4·10⁻⁷ rad (Abramowitz & Stegun 4.4.49 on [0, 1], |ε| ≤ 2·10⁻⁸, plus octant reduction; the
// rest is float rounding of the ratio, of the constants π and π/2 and of a result near ±π, whose ulp is
// 2.4·10⁻⁷; measured worst 3.1·10⁻⁷ over 2·10⁸ samples): about 5× faster than atan2f. Returns 0 for (0, 0).
// Scan and map points go through the same function, so the filter's angles are consistent with each other.
inline float fast_atan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = ax > ay ? ax : ay, mn = ax > ay ? ay : ax;
  if (mx == 0.0f) return 0.0f;
  const float a = mn / mx, s = a * a;
  float r = 0.0028662257f;
  r = r * s - 0.0161657367f;
  r = r * s + 0.0429096138f;
  r = r * s - 0.0752896400f;
  r = r * s + 0.1065626393f;
  r = r * s - 0.1420889944f;
  r = r * s + 0.1999355085f;
  r = r * s - 0.3333314528f;
  r = (r * s + 1.0f) * a;
  if (ay > ax) r = 1.57079632679f - r;
  if (x < 0) r = 3.14159265359f - r;
  return y < 0 ? -r : r;
}

// Elevation φ = asin(z/‖p‖) (computed as atan2(z, ‖p_xy‖)) and azimuth θ = atan2(y, x), rad.
inline Eigen::Vector2f spherical_angles(const Eigen::Vector3f& p) {
  return {fast_atan2(p.z(), std::sqrt(p.x() * p.x() + p.y() * p.y())), fast_atan2(p.y(), p.x())};
}

// The probability update of ALGORITHMS.md §4 for map point m (sensor frame) with unit normal n, given its
// nearest scan point q (sensor frame) at squared angular distance `angle_sq` (≤ (2β_h)²). Returns the new
// probability, or nullopt when the map point lies beyond the hit's reach (‖q‖ + ε_D + ε_A‖q‖ < ‖m‖: occluded).
std::optional<float> update_probability_dynamic(float p, const Eigen::Vector3f& m, const Eigen::Vector3f& n,
                                                const Eigen::Vector3f& q, float angle_sq,
                                                const DynamicFilterOptions& options);

// The surface-aware variant (DynamicFilterOptions::surface_aware) for a map point m on a surface with unit
// normal n known over `reach` around it. On flat ground seen at grazing incidence the nearest beam in angle of a
// map point lying between two rings hits the ground metres farther; compared with the point itself, that always
// looks like a beam passing through it, and the ground erodes scan after scan. Instead:
//  - the beam crosses m's tangent plane within `reach` of m: the §4 rule compares the hit with that crossing
//    (along the beam) instead of with m;
//  - it crosses it farther away (or runs parallel to it) and its hit lies on that plane (within ε_D + ε_A‖q‖):
//    it saw m's surface elsewhere, no evidence about m (nullopt);
//  - otherwise it went past m's surface to something else: the §4 rule on m itself.
std::optional<float> update_probability_dynamic_surface(float p, const Eigen::Vector3f& m, const Eigen::Vector3f& n,
                                                        float reach, const Eigen::Vector3f& q, float angle_sq,
                                                        const DynamicFilterOptions& options);

// The scan on an (elevation, azimuth) grid.
class AngularIndex {
 public:
  struct Entry {
    float phi, theta, range;
    Eigen::Vector3f point;  // sensor frame
  };
  // `bin` in rad; reach of a point = range·(1 + eps_a) + eps_d (what the culling compares with); `window` the
  // nearest-neighbour search radius (2β_h) that reach_near() covers.
  void build(const Eigen::Matrix3Xf& points, float bin, float eps_a, float eps_d, float window = 0.02f);
  bool empty() const { return entries_.empty(); }
  std::size_t size() const { return entries_.size(); }
  const Entry& entry(int i) const { return entries_[static_cast<std::size_t>(i)]; }
  // range·(1 + eps_a) + eps_d of entry i (what reach_near() and max_reach() take the maximum of).
  float reach(int i) const { return reaches_[static_cast<std::size_t>(i)]; }
  // Nearest point in (φ, θ) with squared angular distance ≤ max_sq (θ differences wrap); −1 when none.
  int nearest(float phi, float theta, float max_sq, float& sq) const;
  // Largest reach among the points whose bin lies within the search window (±2β_h, the `dilation` given to
  // build()) of the bin of (φ, θ); negative when none. One read: a map point farther than this can have no
  // update (its nearest beam, if any, stops in front of it), nor can one with no beam near it.
  float reach_near(float phi, float theta) const {
    if (entries_.empty()) return -1.0f;
    const int r = row_of(phi) - row0_;
    if (r < -dilation_ || r >= row_count_ + dilation_) return -1.0f;
    const int rr = std::clamp(r, 0, row_count_ - 1);
    return dilated_[static_cast<std::size_t>(rr) * static_cast<std::size_t>(cols_) + static_cast<std::size_t>(col_of(theta))];
  }
  // Largest reach among the points in the bins overlapping [phi0, phi1] × [theta0, theta1] (theta may extend
  // past ±π: it wraps; a span ≥ 2π is the full circle); negative when there is none. A superset of the points
  // in the window, so a conservative bound for culling.
  float max_reach(float phi0, float phi1, float theta0, float theta1) const;

 private:
  int row_of(float phi) const {
    const int r = static_cast<int>(std::floor((phi + 0.5f * 3.14159265358979f) * inv_bin_phi_));
    return std::clamp(r, 0, rows_ - 1);
  }
  int col_of(float theta) const {
    int c = static_cast<int>(std::floor((theta + 3.14159265358979f) * inv_bin_theta_));
    // θ is within [−π, π] up to rounding (and a little beyond for window bounds): wrap without a division.
    while (c >= cols_) c -= cols_;
    while (c < 0) c += cols_;
    return c;
  }
  float bin_phi_ = 0, bin_theta_ = 0, inv_bin_phi_ = 0, inv_bin_theta_ = 0;
  int rows_ = 0, cols_ = 0;       // full sphere
  int row0_ = 0, row_count_ = 0;  // rows holding points
  std::vector<Entry> entries_;    // sorted by bin
  std::vector<float> phis_, thetas_;  // the same, as arrays (the nearest search reads only these)
  std::vector<float> reaches_;
  std::vector<std::uint8_t> row_empty_;  // per row of [row0, row0 + row_count): no point in it
  std::vector<std::uint32_t> start_;  // per bin of rows [row0, row0 + row_count): first entry, plus the end
  struct Level {
    int rows = 0, cols = 0;
    std::vector<float> reach;  // max reach per coarse bin, −1 when empty
  };
  std::vector<Level> levels_;  // levels_[l] has bins of 2^l × 2^l base bins
  std::vector<float> dilated_;  // max reach over ±dilation_ bins (rows clamped, columns wrapped)
  int dilation_ = 0;
  std::vector<float> scratch_reach_;
};

struct DynamicFilterStats {
  std::int64_t blocks_in_range = 0, blocks_culled = 0;
  std::int64_t points_in_range = 0;  // map points within the sensor range in non-culled blocks
  std::int64_t points_occluded = 0;  // of those, rejected by the one-lookup reach test
  std::int64_t points_searched = 0;  // nearest-beam searches
  std::int64_t points_no_beam = 0;   // of those, no beam within 2β_h
  std::int64_t points_short_beam = 0;  // of those, the nearest beam stops in front (no update)
  std::int64_t points_updated = 0;   // probability changed (a beam within 2β_h and within reach)
  std::int64_t surface_updates = 0;  // of those, through the surface-aware comparison
  std::int64_t points_removed = 0;
};

class DynamicPointFilter {
 public:
  // ρ and normals.max_distance: what counts as a reliable surface for the surface-aware comparison.
  DynamicPointFilter(const DynamicFilterOptions& options, double sensor_range, double rho = 0.1,
                     double normal_max_distance = 1.0);
  // Updates the map points within sensor_range of the sensor using `scan` (sensor frame, the deskewed scan,
  // robot body and points beyond the range removed) taken at T_map_sensor. Points above τ_d get kRemoved (their
  // blocks are marked modified; LocalMap::commit() drops them) and their positions are appended to `removed`.
  // Call before new points are appended (tails are not visited).
  DynamicFilterStats apply(LocalMap& map, const Eigen::Matrix3Xf& scan, const Isometry3& T_map_sensor,
                           std::vector<Eigen::Vector3f>& removed);
  const AngularIndex& index() const { return index_; }
  // The update of one map point (m: its position in the sensor frame; Rt: map → sensor rotation) given its
  // nearest scan point q at squared angular distance angle_sq: the surface-aware rule for points on a surface,
  // ALGORITHMS.md §4 for the others (or for every point when surface_aware is off).
  std::optional<float> update_point(const MapPoint& mp, const Eigen::Vector3f& m, const Eigen::Matrix3f& Rt,
                                    const Eigen::Vector3f& q, float angle_sq) const;

 private:
  DynamicFilterOptions o_;
  double range_;
  float rho_, max_neighbour_;
  AngularIndex index_;
};

}  // namespace wiln::mapping

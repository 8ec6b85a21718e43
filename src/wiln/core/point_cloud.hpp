#pragma once
// PointCloud: float xyz plus named per-point descriptors, the "DataPoints" of libpointmatcher's vocabulary.
// Storage is one 3×N matrix for positions and one dim×N matrix per descriptor (column = point), so a cloud
// is a handful of contiguous buffers: no per-point heap allocation, and every field is an Eigen view.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace wiln {

// Descriptor names used across modules (a reader keeps a file's other fields under their own names).
namespace descriptor {
inline constexpr std::string_view kNormals = "normals";            // 3: unit surface normal
inline constexpr std::string_view kNormalValid = "normal_valid";   // 1: 1 = well-defined, 0 = degenerate
inline constexpr std::string_view kIntensity = "intensity";        // 1
inline constexpr std::string_view kTime = "time";                  // 1: seconds relative to PointCloud::stamp
inline constexpr std::string_view kRing = "ring";                  // 1: laser index
inline constexpr std::string_view kProbabilityDynamic = "probability_dynamic";  // 1, mapping (§3.3)
inline constexpr std::string_view kObservationDirection = "observation_direction";  // 3: point → sensor
}  // namespace descriptor

struct Descriptor {
  std::string name;
  Eigen::MatrixXf data;  // dim × N
  // Directions (normals, observation directions) rotate with the cloud; scalars do not.
  bool is_direction = false;
  int dim() const { return static_cast<int>(data.rows()); }
};

class PointCloud {
 public:
  using Points = Eigen::Matrix<float, 3, Eigen::Dynamic>;
  using Index = Eigen::Index;

  PointCloud() = default;
  explicit PointCloud(Index n) : points_(3, n) {}
  explicit PointCloud(Points pts) : points_(std::move(pts)) {}

  Index size() const { return points_.cols(); }
  bool empty() const { return points_.cols() == 0; }

  Points& points() { return points_; }
  const Points& points() const { return points_; }
  auto point(Index i) { return points_.col(i); }
  auto point(Index i) const { return points_.col(i); }

  // Descriptors. add_descriptor() replaces an existing one of the same name. Adding a descriptor may
  // invalidate references to the others (they live in one vector): add first, then take references.
  bool has(std::string_view name) const { return find(name) != nullptr; }
  Eigen::MatrixXf& add_descriptor(std::string_view name, int dim, float fill = 0.0f, bool is_direction = false);
  Eigen::MatrixXf& descriptor(std::string_view name);              // throws wiln::Error when absent
  const Eigen::MatrixXf& descriptor(std::string_view name) const;  // throws wiln::Error when absent
  const Descriptor* find(std::string_view name) const;
  Descriptor* find(std::string_view name);
  void remove_descriptor(std::string_view name);
  const std::vector<Descriptor>& descriptors() const { return descriptors_; }

  // Resizes positions and every descriptor (new columns are uninitialised).
  void resize(Index n);
  // Copies the listed points (with every descriptor).
  PointCloud select(std::span<const Index> indices) const;
  // In-place compaction: keeps point i where keep[i] != 0. Returns how many were removed.
  Index keep_if(std::span<const std::uint8_t> keep);
  // Appends another cloud's points. Descriptors present in both are appended; a descriptor present in only
  // one side is an error (throws wiln::Error), so that no field silently gets garbage.
  void append(const PointCloud& other);
  // Applies a rigid transform to positions and every direction descriptor.
  void transform(const Eigen::Isometry3d& T);
  PointCloud transformed(const Eigen::Isometry3d& T) const;

  // Removes NaN / inf positions and, when drop_zero, exact (0,0,0) (a lidar's "no return"). Returns counts.
  struct InvalidCounts {
    Index non_finite = 0;
    Index zero = 0;
    Index total() const { return non_finite + zero; }
  };
  InvalidCounts count_invalid() const;
  InvalidCounts drop_invalid(bool drop_zero = true);

  double stamp = 0.0;  // acquisition time of the scan, seconds (0 when unknown)
  std::string frame;   // frame name, informative

 private:
  Points points_;
  std::vector<Descriptor> descriptors_;
};

}  // namespace wiln

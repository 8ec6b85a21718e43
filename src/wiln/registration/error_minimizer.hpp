#pragma once
// Error minimizers (report §3.2, eq. 2; ALGORITHMS.md §1).
//  - point-to-plane: residual r = (p − q)·n with n the reference normal at q; linearized row
//    F = [p × n ; n] (6-DOF) or F = [(ẑ × p)·n ; n] (4-DOF: x, y, z, yaw; roll and pitch stay as the prior
//    gave them, the report's choice); A = Σ w F Fᵀ, b = −Σ w F r, A x = b. The update is applied on the
//    left of the current estimate, in the reference frame, so 4-DOF never changes roll or pitch.
//  - point-to-point (for comparison): closed form (weighted Kabsch; yaw-only Kabsch for 4-DOF).
// A is the minimizer's normal matrix; its eigen-decomposition at the solution tells which directions the
// geometry constrains (localizability, report §6.1).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "wiln/core/transform.hpp"
#include "wiln/registration/matcher.hpp"

namespace wiln::registration {

enum class ErrorMinimizerType { PointToPlane, PointToPoint };

struct ErrorMinimizerOptions {
  ErrorMinimizerType type = ErrorMinimizerType::PointToPlane;
  // The report (§3.2) optimizes x, y, z and yaw only, "assuming that the prior roll and pitch angles are
  // already optimal", which needs a precisely calibrated IMU. With a MEMS IMU and the Madgwick prior
  // (0.4° median tilt error in the simulated forest) that costs 1.2 % of vertical drift and a map layered in z;
  // wiln therefore optimizes all six by default (docs/teach_repeat.md gives the measurement).
  bool force_4dof = false;
};

struct MinimizerInput {
  const Eigen::Matrix3Xf* reading = nullptr;    // reading points in the reference's centered frame
  const Eigen::Matrix3Xf* reference = nullptr;  // centered reference points
  const Eigen::MatrixXf* normals = nullptr;     // 3×M reference normals (point-to-plane)
  const Eigen::MatrixXf* normal_valid = nullptr;  // 1×M, pairs on degenerate normals are skipped
  const Matches* matches = nullptr;
  const std::vector<float>* weights = nullptr;
};

struct MinimizerOutput {
  bool ok = false;
  std::string failure;        // why not ok
  Isometry3 delta = Isometry3::Identity();  // to apply on the left, in the centered frame
  Eigen::MatrixXd normal_matrix;  // A: 6×6 (rx ry rz tx ty tz) or 4×4 (yaw tx ty tz)
  double weighted_squared_error = 0;  // Σ w r² before the update
  double weighted_abs_error = 0;      // Σ w |r|
  double weight_sum = 0;
  std::size_t pairs = 0;  // pairs with w > 0 used
};

class ErrorMinimizer {
 public:
  explicit ErrorMinimizer(const ErrorMinimizerOptions& options) : options_(options) {}
  const ErrorMinimizerOptions& options() const { return options_; }
  int dof() const { return options_.force_4dof ? 4 : 6; }
  // Computes the update; with solve = false only the errors and A (diagnostics at the solution).
  MinimizerOutput minimize(const MinimizerInput& in, bool solve = true) const;

 private:
  ErrorMinimizerOptions options_;
};

}  // namespace wiln::registration

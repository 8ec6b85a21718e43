#pragma once
// Rigid-transform helpers in double precision. Conventions: T maps points from a child frame into a parent
// frame (p_parent = T · p_child), as the report's ^G_L T. Euler angles are roll-pitch-yaw with
// R = Rz(yaw) · Ry(pitch) · Rx(roll).
#include <Eigen/Geometry>
#include <iosfwd>
#include <string>

namespace wiln {

using Isometry3 = Eigen::Isometry3d;

Isometry3 from_xyz_rpy(double x, double y, double z, double roll, double pitch, double yaw);
Eigen::Vector3d rpy_of(const Eigen::Matrix3d& R);  // (roll, pitch, yaw)
double yaw_of(const Eigen::Matrix3d& R);
double rotation_angle(const Eigen::Matrix3d& R);   // angle of the axis-angle form, [0, π]
// Projects a nearly-orthonormal matrix to SO(3) (a parsed 4×4 with 6 printed digits is not exactly one).
Eigen::Matrix3d orthonormalized(const Eigen::Matrix3d& R);

// Parses "x y z roll pitch yaw" (six numbers, radians). Throws wiln::Error on anything else.
Isometry3 parse_xyz_rpy(const std::string& text);
// Reads a 4×4 homogeneous matrix (16 numbers, row-major, whitespace or commas). Throws wiln::FileError on a
// file that holds anything else, or whose last row is not 0 0 0 1.
Isometry3 read_matrix_file(const std::string& path);
Isometry3 parse_matrix(const std::string& text, const std::string& origin);

// Translation and rotation difference of two transforms: |Δt| in metres and the angle of ΔR in radians.
struct PoseError {
  double translation = 0;
  double rotation = 0;
};
PoseError pose_error(const Isometry3& estimate, const Isometry3& truth);

std::string format_matrix(const Isometry3& T, int precision = 9);

}  // namespace wiln

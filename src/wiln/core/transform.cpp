#include "wiln/core/transform.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <vector>

#include "wiln/core/error.hpp"

namespace wiln {

Isometry3 from_xyz_rpy(double x, double y, double z, double roll, double pitch, double yaw) {
  Isometry3 T = Isometry3::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

Eigen::Vector3d rpy_of(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

double rotation_angle(const Eigen::Matrix3d& R) {
  // acos is ill-conditioned near 0; atan2 of the (sin, cos) pair is accurate over the whole range.
  const double c = (R.trace() - 1.0) / 2.0;
  const Eigen::Vector3d axis(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(axis.norm() / 2.0, c);
}

Eigen::Matrix3d orthonormalized(const Eigen::Matrix3d& R) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0) U.col(2) *= -1;
  return U * V.transpose();
}

Isometry3 parse_xyz_rpy(const std::string& text) {
  std::istringstream in(text);
  double v[6];
  for (double& x : v)
    if (!(in >> x)) throw Error("initial pose '" + text + "': expected six numbers \"x y z roll pitch yaw\"");
  std::string rest;
  if (in >> rest) throw Error("initial pose '" + text + "': more than six numbers");
  for (double x : v)
    if (!std::isfinite(x)) throw Error("initial pose '" + text + "': values must be finite");
  return from_xyz_rpy(v[0], v[1], v[2], v[3], v[4], v[5]);
}

Isometry3 parse_matrix(const std::string& text, const std::string& origin) {
  std::string t = text;
  for (char& c : t)
    if (c == ',' || c == ';') c = ' ';
  std::istringstream in(t);
  std::vector<double> v;
  std::string tok;
  while (in >> tok) {
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0')
      throw FileError::whole(origin, "4x4 matrix: '" + tok + "' is not a number");
    if (!std::isfinite(x)) throw FileError::whole(origin, "4x4 matrix: non-finite value '" + tok + "'");
    v.push_back(x);
  }
  if (v.size() != 16)
    throw FileError::whole(origin, "4x4 matrix: expected 16 numbers, found " + std::to_string(v.size()));
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = v[static_cast<size_t>(r * 4 + c)];
  if (std::abs(M(3, 0)) > 1e-9 || std::abs(M(3, 1)) > 1e-9 || std::abs(M(3, 2)) > 1e-9 || std::abs(M(3, 3) - 1) > 1e-9)
    throw FileError::whole(origin, "4x4 matrix: last row must be 0 0 0 1");
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0)
    throw FileError::whole(origin, "4x4 matrix: the rotation block is not a rotation");
  Isometry3 T = Isometry3::Identity();
  T.linear() = orthonormalized(R);
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

Isometry3 read_matrix_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw FileError::whole(path, "cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_matrix(ss.str(), path);
}

PoseError pose_error(const Isometry3& estimate, const Isometry3& truth) {
  const Isometry3 d = truth.inverse() * estimate;
  return {(estimate.translation() - truth.translation()).norm(), rotation_angle(d.linear())};
}

std::string format_matrix(const Isometry3& T, int precision) {
  std::ostringstream os;
  os << std::setprecision(precision);
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) os << (c ? " " : "") << std::setw(precision + 6) << M(r, c);
    os << "\n";
  }
  return os.str();
}

}  // namespace wiln

#pragma once
// A regular 2-D scalar field over the world (terrain height, snow depth, canopy cover). Values sit on the
// lattice nodes; in-between values use the same two-triangle split as the ground mesh (diagonal from node
// (i, j) to (i+1, j+1)), so the vehicle rides exactly on the surface the lidar sees.
#include <Eigen/Core>
#include <vector>

#include "wiln/sim/mesh.hpp"

namespace wiln::sim {

class Grid {
 public:
  Grid() = default;
  Grid(Eigen::Vector2d origin, double resolution, int nx, int ny, float fill = 0.0f);

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  double resolution() const { return res_; }
  const Eigen::Vector2d& origin() const { return origin_; }
  Eigen::Vector2d node(int i, int j) const { return origin_ + Eigen::Vector2d(i * res_, j * res_); }
  Eigen::Vector2d max_corner() const { return node(nx_ - 1, ny_ - 1); }
  bool inside(const Eigen::Vector2d& p) const;

  float& at(int i, int j) { return v_[static_cast<size_t>(j) * nx_ + i]; }
  float at(int i, int j) const { return v_[static_cast<size_t>(j) * nx_ + i]; }
  const std::vector<float>& values() const { return v_; }

  // Piecewise-linear value at p (clamped to the grid).
  double sample(const Eigen::Vector2d& p) const;
  // Gradient of the piecewise-linear surface at p.
  Eigen::Vector2d gradient(const Eigen::Vector2d& p) const;

  // The surface z = value as a triangle mesh (2 triangles per cell).
  TriangleMesh mesh() const;

 private:
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  double res_ = 1.0;
  int nx_ = 0, ny_ = 0;
  std::vector<float> v_;
};

}  // namespace wiln::sim

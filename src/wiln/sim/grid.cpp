#include "wiln/sim/grid.hpp"

#include <algorithm>
#include <cmath>

#include "wiln/core/error.hpp"

namespace wiln::sim {

Grid::Grid(Eigen::Vector2d origin, double resolution, int nx, int ny, float fill)
    : origin_(origin), res_(resolution), nx_(nx), ny_(ny), v_(static_cast<size_t>(nx) * ny, fill) {
  if (nx < 2 || ny < 2 || !(resolution > 0)) throw Error("sim: a grid needs at least 2×2 nodes");
}

bool Grid::inside(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d q = (p - origin_) / res_;
  return q.x() >= 0 && q.y() >= 0 && q.x() <= nx_ - 1 && q.y() <= ny_ - 1;
}

namespace {
struct Cell {
  int i, j;
  double u, v;
};
Cell locate(const Eigen::Vector2d& p, const Eigen::Vector2d& origin, double res, int nx, int ny) {
  const double gx = std::clamp((p.x() - origin.x()) / res, 0.0, nx - 1.0);
  const double gy = std::clamp((p.y() - origin.y()) / res, 0.0, ny - 1.0);
  const int i = std::min(static_cast<int>(gx), nx - 2), j = std::min(static_cast<int>(gy), ny - 2);
  return {i, j, gx - i, gy - j};
}
}  // namespace

double Grid::sample(const Eigen::Vector2d& p) const {
  const Cell c = locate(p, origin_, res_, nx_, ny_);
  const double h00 = at(c.i, c.j), h10 = at(c.i + 1, c.j), h01 = at(c.i, c.j + 1), h11 = at(c.i + 1, c.j + 1);
  if (c.u >= c.v) return h00 + c.u * (h10 - h00) + c.v * (h11 - h10);
  return h00 + c.v * (h01 - h00) + c.u * (h11 - h01);
}

Eigen::Vector2d Grid::gradient(const Eigen::Vector2d& p) const {
  const Cell c = locate(p, origin_, res_, nx_, ny_);
  const double h00 = at(c.i, c.j), h10 = at(c.i + 1, c.j), h01 = at(c.i, c.j + 1), h11 = at(c.i + 1, c.j + 1);
  if (c.u >= c.v) return Eigen::Vector2d(h10 - h00, h11 - h10) / res_;
  return Eigen::Vector2d(h11 - h01, h01 - h00) / res_;
}

TriangleMesh Grid::mesh() const {
  TriangleMesh m;
  m.vertices.reserve(v_.size());
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i) {
      const Eigen::Vector2d q = node(i, j);
      m.vertices.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()), at(i, j));
    }
  m.triangles.reserve(static_cast<size_t>(nx_ - 1) * (ny_ - 1) * 2);
  for (int j = 0; j + 1 < ny_; ++j)
    for (int i = 0; i + 1 < nx_; ++i) {
      const auto n00 = static_cast<std::uint32_t>(j * nx_ + i), n10 = n00 + 1;
      const auto n01 = static_cast<std::uint32_t>((j + 1) * nx_ + i), n11 = n01 + 1;
      m.triangles.push_back({n00, n10, n11});
      m.triangles.push_back({n00, n11, n01});
    }
  return m;
}

}  // namespace wiln::sim

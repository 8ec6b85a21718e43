#include "wiln/mapping/cell_window.hpp"

#include <cmath>
#include <cstdlib>

#include "wiln/core/error.hpp"

namespace wiln::mapping {

CellWindow::CellWindow(double cell_size, double sensor_range, int buffer_cells, int rewindow_cells)
    : cell_size_(cell_size), range_(sensor_range), buffer_(buffer_cells), rewindow_(rewindow_cells) {
  if (!(cell_size > 0) || !(sensor_range >= 0) || buffer_cells < 0 || rewindow_cells < 1 ||
      buffer_cells < rewindow_cells - 1)
    throw Error("CellWindow: need cell_size > 0, sensor_range ≥ 0, rewindow_cells ≥ 1 and buffer_cells ≥ "
                "rewindow_cells − 1");
}

int CellWindow::inf_index(double x, double v, double r) { return static_cast<int>(std::ceil((x - r) / v - 1.0)); }
int CellWindow::sup_index(double x, double v, double r) { return static_cast<int>(std::floor((x + r) / v)); }

bool CellWindow::update(const Eigen::Vector3d& p) {
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > kMaxCoordinate)
    throw Error("CellWindow: the sensor position is not finite or beyond the supported extent");
  bool changed = !initialized_;
  for (int a = 0; a < 3; ++a) {
    const int i = inf_index(p[a], cell_size_, range_), s = sup_index(p[a], cell_size_, range_);
    if (!initialized_ || std::abs(i - inf_[a]) >= rewindow_) {
      changed |= initialized_ && i != inf_[a];
      inf_[a] = i;
    }
    if (!initialized_ || std::abs(s - sup_[a]) >= rewindow_) {
      changed |= initialized_ && s != sup_[a];
      sup_[a] = s;
    }
  }
  initialized_ = true;
  return changed;
}

CellRange CellWindow::range() const {
  CellRange r;
  for (int a = 0; a < 3; ++a) {
    r.lo[static_cast<std::size_t>(a)] = inf_[static_cast<std::size_t>(a)] - buffer_;
    r.hi[static_cast<std::size_t>(a)] = sup_[static_cast<std::size_t>(a)] + buffer_;
  }
  return r;
}

}  // namespace wiln::mapping

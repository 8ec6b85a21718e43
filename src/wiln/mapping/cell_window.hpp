#pragma once
// Which cells the local map holds (report §3.3, Fig. 4; ALGORITHMS.md §5). Per axis, for sensor coordinate x:
//   inf(x) = ceil((x − r)/v_s − 1),  sup(x) = floor((x + r)/v_s),
// and the loaded cells are [inf − b, sup + b] (b = 2 buffer cells) — a cube of 2r plus two cells on each
// side. Hysteresis: each of the six bounds follows the sensor only once it has moved by at least 2 cells
// (the sensor crossed two cell borders), so a robot oscillating on a border causes no loading; the window's
// size varies as a consequence (Fig. 4, pose R_t2).
#include <Eigen/Core>
#include <array>
#include <optional>

#include "wiln/mapping/local_map.hpp"

namespace wiln::mapping {

struct CellRange {
  std::array<int, 3> lo{0, 0, 0}, hi{-1, -1, -1};  // inclusive
  bool contains(const CellKey& k) const {
    return k.i >= lo[0] && k.i <= hi[0] && k.j >= lo[1] && k.j <= hi[1] && k.k >= lo[2] && k.k <= hi[2];
  }
  bool operator==(const CellRange&) const = default;
};

class CellWindow {
 public:
  CellWindow(double cell_size, double sensor_range, int buffer_cells = 2, int rewindow_cells = 2);

  static int inf_index(double x, double cell_size, double range);
  static int sup_index(double x, double cell_size, double range);

  // Follows the sensor position; returns true when the window changed (always on the first call).
  bool update(const Eigen::Vector3d& sensor);
  bool initialized() const { return initialized_; }
  CellRange range() const;  // valid once initialized
  // The window the rule gives right now, for tests: bounds inf/sup (before the buffer).
  const std::array<int, 3>& inf() const { return inf_; }
  const std::array<int, 3>& sup() const { return sup_; }

 private:
  double cell_size_, range_;
  int buffer_, rewindow_;
  bool initialized_ = false;
  std::array<int, 3> inf_{}, sup_{};
};

}  // namespace wiln::mapping

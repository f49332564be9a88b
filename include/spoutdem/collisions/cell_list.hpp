// Cell list for the event-driven engine: a uniform grid over the vessel box [0, L]^3 with per-axis
// periodic wrap. A "small" sphere (diameter ≤ the cell edge) is listed in the one cell holding
// its centre, so every partner it can touch lies in the 27 cells around it; a "large" sphere
// (diameter > cell edge, e.g. the big component of a size-ratio-10 mixture) is registered in
// every cell its bounding box [x − R, x + R] overlaps, so small spheres still find it in their 27
// cells and it finds small spheres in its box grown by one cell. Both change cells only at
// face-crossing events, so the cell of a sphere is an integer tracked exactly, never recomputed
// from a rounded position. Inside a step positions and cell coordinates are unwrapped (a sphere
// that leaves through a periodic face keeps its straight line); only cell lookups wrap, and
// the store gets positions wrapped into [0, L) at the end of the step. Lengths in m.
//
// Cell size (auto_cell_size): the largest diameter within a factor 1.6 of the median diameter.
// For a narrow PSD that is the largest sphere (no large spheres at all); for a bidisperse 10:1
// mixture it is the small diameter, so the many small spheres scan ~15 neighbours each instead
// of ~10³ times more with a cell sized for the big ones (measured: bench_collisions BM_Bidisperse).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "spoutdem/geometry/vessel.hpp"

namespace spoutdem::collisions {

inline constexpr std::uint32_t kNoParticle = 0xffffffffu;

/// The grid: n cells per axis of edge cell = length/n.
struct GridGeometry {
  std::array<int, 3> n = {1, 1, 1};
  std::array<double, 3> cell = {0.0, 0.0, 0.0};
  std::array<double, 3> length = {0.0, 0.0, 0.0};
  std::array<bool, 3> periodic = {false, false, false};

  /// Cells of edge at least `target` (fewer where the box is short; at least 4 along a periodic
  /// axis, so that cell neighbours are nearest images), coarsened until at most max_cells.
  static GridGeometry make(const geometry::Vessel& vessel, double target, std::size_t max_cells);

  std::size_t count() const {
    return static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]) *
           static_cast<std::size_t>(n[2]);
  }
  double min_cell() const;
  std::uint32_t linear(int cx, int cy, int cz) const {
    return static_cast<std::uint32_t>((cz * n[1] + cy) * n[0] + cx);
  }
  /// Cell coordinate of position component x (floor, clamped to [0, n − 1]).
  int coord(double x, int k) const;
  /// An unwrapped cell coordinate wrapped into [0, n) on a periodic axis; −1 if outside the
  /// grid on an axis with walls.
  int wrap(int c, int k) const {
    if (c >= 0 && c < n[k]) return c;
    if (!periodic[k]) return -1;
    const int m = c % n[k];
    return m < 0 ? m + n[k] : m;
  }
};

/// The largest diameter within a factor 1.6 of the median (see the header comment); 0 if empty.
double auto_cell_size(std::span<const double> diameters);

/// Membership: doubly linked lists of small spheres per cell (O(1) insert and remove) and, only
/// when large spheres exist, a vector of registered large spheres per cell.
class CellList {
 public:
  void reset(std::size_t cells, std::size_t particles, bool with_large);
  void insert(std::uint32_t i, std::uint32_t cell) {
    const std::uint32_t h = head_[cell];
    next_[i] = h;
    prev_[i] = kNoParticle;
    if (h != kNoParticle) prev_[h] = i;
    head_[cell] = i;
  }
  void remove(std::uint32_t i, std::uint32_t cell) {
    const std::uint32_t a = prev_[i], b = next_[i];
    if (a == kNoParticle) {
      head_[cell] = b;
    } else {
      next_[a] = b;
    }
    if (b != kNoParticle) prev_[b] = a;
  }
  std::uint32_t head(std::uint32_t cell) const { return head_[cell]; }
  std::uint32_t next(std::uint32_t i) const { return next_[i]; }

  bool has_large() const { return !large_.empty(); }
  void add_large(std::uint32_t cell, std::uint32_t i) { large_[cell].push_back(i); }
  void remove_large(std::uint32_t cell, std::uint32_t i);
  const std::vector<std::uint32_t>& large(std::uint32_t cell) const { return large_[cell]; }

 private:
  std::vector<std::uint32_t> head_, next_, prev_;
  std::vector<std::vector<std::uint32_t>> large_;
};

}  // namespace spoutdem::collisions

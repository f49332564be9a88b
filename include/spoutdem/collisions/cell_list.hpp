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

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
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

/// Calls f(c) for the linear index c of each of the up to 27 cells around cell (cx, cy, cz) (z,
/// then y, then x ascending: a fixed order, so that a scan's ties are deterministic), wrapped on
/// periodic axes and leaving out those beyond a wall. The neighbour scan of every cell search in
/// the project: the engine's neighbour lists and cell crossings, the growth resolver and the
/// spray's capture search.
template <class F>
void for_each_neighbour_cell(const GridGeometry& g, int cx, int cy, int cz, F&& f) {
  for (int dz = -1; dz <= 1; ++dz) {
    const int z = g.wrap(cz + dz, 2);
    if (z < 0) continue;
    for (int dy = -1; dy <= 1; ++dy) {
      const int y = g.wrap(cy + dy, 1);
      if (y < 0) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = g.wrap(cx + dx, 0);
        if (x < 0) continue;
        f(g.linear(x, y, z));
      }
    }
  }
}

/// Static binning of points into the cells of a grid (compressed rows: a counting sort, stable
/// in index order). For searches over a set that does not move while it is searched (the spray's
/// particles within a step, the engine's initial order); CellList below is the one that moves.
class CellBins {
 public:
  /// Bins n points; position(i) returns point i's coordinates (any type with operator[]),
  /// wrapped into the box on periodic axes.
  template <class Position>
  void build(const GridGeometry& g, std::size_t n, Position&& position) {
    windowed_ = false;
    start_.assign(g.count() + 1, 0);
    cell_of_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& x = position(i);
      cell_of_[i] = g.linear(g.coord(x[0], 0), g.coord(x[1], 1), g.coord(x[2], 2));
      ++start_[cell_of_[i] + 1];
    }
    for (std::size_t c = 0; c < g.count(); ++c) start_[c + 1] += start_[c];
    order_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      order_[start_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
    // start_[c] now holds the end of cell c: shift back to the starts.
    for (std::size_t c = g.count(); c > 0; --c) start_[c] = start_[c - 1];
    start_[0] = 0;
  }
  /// As build(), for the points whose cell lies in the box of cells [lo, hi] (inclusive per axis,
  /// clamped to the grid; the whole axis where it is periodic) only: cell() of a cell outside the
  /// box is empty, so a search that visits only cells of the box sees exactly what build() would
  /// give it, in the same order. The cost is the box's cells and the points (a point more than a
  /// cell outside the box on an axis is left out without its cell being computed), not the whole
  /// grid: the spray bins only the particles near its droplets. cell_of() and order() are those
  /// of the box's cells (kNoParticle for a point left out).
  template <class Position>
  void build_window(const GridGeometry& g, std::array<int, 3> lo, std::array<int, 3> hi,
                    std::size_t n, Position&& position) {
    std::array<double, 3> xlo{}, xhi{};
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::size_t>(k);
      if (g.periodic[a]) {
        lo[a] = 0;
        hi[a] = g.n[a] - 1;
      }
      lo[a] = std::clamp(lo[a], 0, g.n[a] - 1);
      hi[a] = std::clamp(hi[a], lo[a], g.n[a] - 1);
      // A point in a cell of the box lies less than a cell outside its faces (rounding of
      // x / cell included); coord() clamps points beyond the grid into its edge cells, so there
      // is no bound at the grid's edge.
      constexpr double kInf = std::numeric_limits<double>::infinity();
      xlo[a] = lo[a] > 0 ? (lo[a] - 1) * g.cell[a] : -kInf;
      xhi[a] = hi[a] < g.n[a] - 1 ? (hi[a] + 2) * g.cell[a] : kInf;
      lo_[a] = lo[a];
      w_[a] = hi[a] - lo[a] + 1;
      full_[a] = g.n[a];
    }
    windowed_ = true;
    const std::size_t cells = static_cast<std::size_t>(w_[0]) * static_cast<std::size_t>(w_[1]) *
                              static_cast<std::size_t>(w_[2]);
    start_.assign(cells + 1, 0);
    cell_of_.assign(n, kNoParticle);
    std::size_t m = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto& x = position(i);
      if (x[0] < xlo[0] || x[0] >= xhi[0] || x[1] < xlo[1] || x[1] >= xhi[1] || x[2] < xlo[2] ||
          x[2] >= xhi[2])
        continue;
      const int cx = g.coord(x[0], 0) - lo_[0], cy = g.coord(x[1], 1) - lo_[1],
                cz = g.coord(x[2], 2) - lo_[2];
      if (cx < 0 || cx >= w_[0] || cy < 0 || cy >= w_[1] || cz < 0 || cz >= w_[2]) continue;
      cell_of_[i] = static_cast<std::uint32_t>((cz * w_[1] + cy) * w_[0] + cx);
      ++start_[cell_of_[i] + 1];
      ++m;
    }
    for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
    order_.resize(m);
    for (std::size_t i = 0; i < n; ++i)
      if (cell_of_[i] != kNoParticle) order_[start_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
    for (std::size_t c = cells; c > 0; --c) start_[c] = start_[c - 1];
    start_[0] = 0;
  }
  /// The points of cell c (the grid's linear index), in index order.
  std::span<const std::uint32_t> cell(std::uint32_t c) const {
    if (windowed_) {
      const auto lx = static_cast<std::uint32_t>(full_[0]);
      const auto lxy = lx * static_cast<std::uint32_t>(full_[1]);
      const auto z = static_cast<int>(c / lxy), y = static_cast<int>(c % lxy / lx),
                 x = static_cast<int>(c % lx);
      const int wx = x - lo_[0], wy = y - lo_[1], wz = z - lo_[2];
      if (wx < 0 || wx >= w_[0] || wy < 0 || wy >= w_[1] || wz < 0 || wz >= w_[2]) return {};
      c = static_cast<std::uint32_t>((wz * w_[1] + wy) * w_[0] + wx);
    }
    return {order_.data() + start_[c], order_.data() + start_[c + 1]};
  }
  /// Every point, cell by cell (the sorted order).
  const std::vector<std::uint32_t>& order() const { return order_; }
  /// Linear cell of each point.
  const std::vector<std::uint32_t>& cell_of() const { return cell_of_; }

 private:
  std::vector<std::uint32_t> start_, order_, cell_of_;
  bool windowed_ = false;                   // build_window(): the box of cells binned
  std::array<int, 3> lo_{}, w_{}, full_{};  // its first cell, its size, the grid's
};

/// The largest diameter within a factor 1.6 of the median (see the header comment); 0 if empty.
double auto_cell_size(std::span<const double> diameters);

/// Membership that moves: per cell a contiguous run of `capacity` slots holding its small
/// spheres (insert appends, remove swaps the last one into the hole: O(1) both; the capacity
/// doubles, re-laid out, when a cell fills), so that a scan reads each cell's members as one
/// array instead of chasing list links; and, only when large spheres exist, a vector of
/// registered large spheres per cell. Order within a cell is not meaningful.
class CellList {
 public:
  void reset(std::size_t cells, std::size_t particles, bool with_large);
  void insert(std::uint32_t i, std::uint32_t cell) {
    if (count_[cell] == cap_) grow();
    const std::uint32_t s = count_[cell]++;
    slots_[static_cast<std::size_t>(cell) * cap_ + s] = i;
    slot_of_[i] = s;
  }
  void remove(std::uint32_t i, std::uint32_t cell) {
    std::uint32_t* base = slots_.data() + static_cast<std::size_t>(cell) * cap_;
    const std::uint32_t last = base[--count_[cell]];
    base[slot_of_[i]] = last;
    slot_of_[last] = slot_of_[i];
  }
  /// The small spheres of a cell.
  std::span<const std::uint32_t> members(std::uint32_t cell) const {
    const std::uint32_t* base = slots_.data() + static_cast<std::size_t>(cell) * cap_;
    return {base, base + count_[cell]};
  }

  /// Whether an insert into the cell would grow (re-lay out) every cell's slots.
  bool full(std::uint32_t cell) const { return count_[cell] == cap_; }
  /// Doubles every cell's capacity (what a full cell's insert does by itself): for a caller that
  /// must do it while nothing else reads the list (the two-lane step, search_nlist.cpp).
  void grow();

  bool has_large() const { return !large_.empty(); }
  void add_large(std::uint32_t cell, std::uint32_t i) { large_[cell].push_back(i); }
  void remove_large(std::uint32_t cell, std::uint32_t i);
  const std::vector<std::uint32_t>& large(std::uint32_t cell) const { return large_[cell]; }

 private:
  std::uint32_t cap_ = 0;
  std::vector<std::uint32_t> count_, slots_, slot_of_;
  std::vector<std::vector<std::uint32_t>> large_;
};

}  // namespace spoutdem::collisions

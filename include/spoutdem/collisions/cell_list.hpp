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
  /// The points of cell c, in index order.
  std::span<const std::uint32_t> cell(std::uint32_t c) const {
    return {order_.data() + start_[c], order_.data() + start_[c + 1]};
  }
  /// Every point, cell by cell (the sorted order).
  const std::vector<std::uint32_t>& order() const { return order_; }
  /// Linear cell of each point.
  const std::vector<std::uint32_t>& cell_of() const { return cell_of_; }

 private:
  std::vector<std::uint32_t> start_, order_, cell_of_;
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

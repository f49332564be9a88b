// The static binning layer (collisions/cell_list.hpp): a windowed build gives every cell of its
// box exactly the points of the whole-grid build, in the same order, and nothing elsewhere (the
// spray bins only the particles near its droplets on this guarantee: the same contacts and ties).
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "spoutdem/collisions/cell_list.hpp"
#include "spoutdem/core/rng.hpp"

namespace spoutdem::collisions {
namespace {

std::vector<Vec3> scattered(const Vec3& size, std::size_t n, std::uint64_t seed) {
  std::vector<Vec3> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    CounterRng r(seed, RngStream::test, i);
    // A few hundredths beyond the box on every side: coord() clamps them into the edge cells.
    for (int k = 0; k < 3; ++k) x[i][k] = (1.04 * r.uniform() - 0.02) * size[k];
  }
  // Points on cell faces and corners (the floor of x / cell decides them).
  x.push_back(Vec3(0.0, 0.0, 0.0));
  x.push_back(size);
  return x;
}

void expect_window_matches(const GridGeometry& g, const std::vector<Vec3>& x, std::array<int, 3> lo,
                           std::array<int, 3> hi) {
  const auto at = [&](std::size_t i) -> const Vec3& { return x[i]; };
  CellBins full, window;
  full.build(g, x.size(), at);
  window.build_window(g, lo, hi, x.size(), at);
  std::size_t inside = 0, binned = 0;
  for (int cz = 0; cz < g.n[2]; ++cz)
    for (int cy = 0; cy < g.n[1]; ++cy)
      for (int cx = 0; cx < g.n[0]; ++cx) {
        const std::uint32_t c = g.linear(cx, cy, cz);
        const std::array<int, 3> cc = {cx, cy, cz};
        bool in = true;
        for (int k = 0; k < 3; ++k) {
          const auto a = static_cast<std::size_t>(k);
          const int l = g.periodic[a] ? 0 : std::clamp(lo[a], 0, g.n[a] - 1);
          const int h = g.periodic[a] ? g.n[a] - 1 : std::clamp(hi[a], l, g.n[a] - 1);
          in = in && cc[a] >= l && cc[a] <= h;
        }
        const auto f = full.cell(c), w = window.cell(c);
        if (in) {
          ++inside;
          binned += f.size();
          ASSERT_EQ(std::vector<std::uint32_t>(f.begin(), f.end()),
                    std::vector<std::uint32_t>(w.begin(), w.end()))
              << "cell " << cx << " " << cy << " " << cz;
        } else {
          ASSERT_TRUE(w.empty()) << "cell " << cx << " " << cy << " " << cz;
        }
      }
  EXPECT_GT(inside, 0u);
  EXPECT_EQ(window.order().size(), binned);
}

TEST(CellBins, AWindowHoldsExactlyTheWholeGridsPointsOfItsCells) {
  geometry::Vessel v;
  v.size = Vec3(0.10, 0.05, 0.20);
  const GridGeometry g = GridGeometry::make(v, 0.004, 1u << 20);
  ASSERT_GT(g.n[0], 10);
  const std::vector<Vec3> x = scattered(v.size, 20000, 3);
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  expect_window_matches(g, x, {0, 0, 0}, {nx - 1, ny - 1, nz - 1});         // the whole grid
  expect_window_matches(g, x, {3, 2, 10}, {9, 5, 30});                      // inside
  expect_window_matches(g, x, {-5, -5, -5}, {2, 1, 3});                     // beyond the low edge
  expect_window_matches(g, x, {nx - 3, ny - 2, nz - 4}, {nx + 9, ny, nz});  // beyond the high one
  expect_window_matches(g, x, {4, 4, 4}, {4, 4, 4});                        // one cell
}

TEST(CellBins, APeriodicAxisIsBinnedWhole) {
  geometry::Vessel v;
  v.size = Vec3(0.06, 0.06, 0.06);
  v.periodic = {true, false, false};
  const GridGeometry g = GridGeometry::make(v, 0.005, 1u << 20);
  const std::vector<Vec3> x = scattered(v.size, 8000, 4);
  expect_window_matches(g, x, {2, 2, 2}, {4, 6, 5});
}

}  // namespace
}  // namespace spoutdem::collisions

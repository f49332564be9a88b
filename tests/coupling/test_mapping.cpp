// Particle–grid mapping: every kernel is a partition of unity over the nodes with unknowns of
// every family, at walls, on periodic and collapsed axes (so mapped volume and spread forces are
// conserved to round-off and the momentum a particle gets equals what the gas gives); the
// trilinear kernel interpolates linear fields exactly away from walls; the void fraction is
// clipped at its floor and the clipped cells are counted. The compact stencils (two nodes per
// axis, trilinear and small cubes) give the same weights, to the bit, as the general ones, at
// walls, on periodic and collapsed axes, and the step's mapping through them the same fields.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "spoutdem/core/error.hpp"
#include "spoutdem/core/rng.hpp"
#include "spoutdem/coupling/mapping.hpp"

using namespace spoutdem;
using coupling::MappingKernel;

namespace {

grid::StaggeredGrid make_grid(std::array<bool, 3> periodic, std::array<int, 3> cells = {6, 5, 7}) {
  grid::GridSpec spec;
  spec.cells = cells;
  spec.size_m = Vec3(0.06, 0.04, 0.09);
  spec.periodic = periodic;
  return grid::StaggeredGrid(spec);
}

constexpr MappingKernel kKernels[] = {MappingKernel::trilinear, MappingKernel::cube,
                                      MappingKernel::smooth};

/// Positions covering the interior and the first and last half cell next to every boundary.
Vec3 random_position(const grid::StaggeredGrid& g, std::uint64_t k) {
  CounterRng r(5, RngStream::test, k);
  Vec3 x;
  for (int a = 0; a < 3; ++a) {
    const double u = r.uniform();
    x[a] = u < 0.2   ? 0.5 * g.h(a) * r.uniform()
           : u < 0.4 ? g.size()[a] - 0.5 * g.h(a) * r.uniform()
                     : g.size()[a] * r.uniform();
  }
  return x;
}

void expect_partition_of_unity(const grid::StaggeredGrid& g, double width_cells = 3.0) {
  for (MappingKernel kernel : kKernels) {
    const coupling::Mapper m(g, kernel, width_cells);
    for (std::uint64_t k = 0; k < 2000; ++k) {
      const Vec3 x = random_position(g, k);
      const double d = 0.002 + 0.01 * static_cast<double>(k % 7) / 7.0;
      for (int family = -1; family < 3; ++family) {
        if (family >= 0 && g.collapsed(family)) {
          EXPECT_EQ(m.stencil(family, x, d).count[0], 0);
          continue;
        }
        double sum = 0.0;
        m.stencil(family, x, d).for_each([&](int i, int j, int l, double w) {
          EXPECT_GE(w, 0.0);
          const std::array<int, 3> ijk = {i, j, l};
          for (int a = 0; a < 3; ++a) {
            const int lo = (a == family && !g.periodic(a)) ? 1 : 0;
            const int hi = g.n(a) - 1;
            EXPECT_GE(ijk[a], lo) << "a node without an unknown, axis " << a;
            EXPECT_LE(ijk[a], hi);
          }
          sum += w;
        });
        EXPECT_NEAR(sum, 1.0, 1e-13) << "kernel " << static_cast<int>(kernel) << " family "
                                     << family << " at " << x.transpose();
      }
    }
  }
}

}  // namespace

TEST(Mapping, PartitionOfUnityInAClosedBox) {
  expect_partition_of_unity(make_grid({false, false, false}));
}
TEST(Mapping, PartitionOfUnityPeriodic) {
  expect_partition_of_unity(make_grid({true, true, false}));
}
TEST(Mapping, PartitionOfUnityTwoDimensional) {
  expect_partition_of_unity(make_grid({false, false, false}, {8, 1, 10}));
}

TEST(Mapping, WidestAndNarrowestSmoothKernelsStayPartitionsOfUnity) {
  // gas.mapping_width_cells at its bounds: 5 cells (wider than some axes of this grid, so the
  // box folds at both walls) and 1 cell (the trilinear tent through the general overlap).
  expect_partition_of_unity(make_grid({false, false, false}), 5.0);
  expect_partition_of_unity(make_grid({true, false, true}), 5.0);
  expect_partition_of_unity(make_grid({false, true, false}), 1.0);
  const grid::StaggeredGrid g = make_grid({false, false, false});
  EXPECT_THROW(coupling::Mapper(g, MappingKernel::smooth, 0.5), InputError);
  EXPECT_THROW(coupling::Mapper(g, MappingKernel::smooth, 6.0), InputError);
}

TEST(Mapping, SolidVolumeIsConserved) {
  // Σ_cells ε_p V_cell = Σ V_p to round-off, particles touching walls included.
  for (auto periodic :
       {std::array<bool, 3>{false, false, false}, std::array<bool, 3>{true, false, true}}) {
    const grid::StaggeredGrid g = make_grid(periodic);
    particles::ParticleStore p;
    p.resize(500);
    double total = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.position[i] = random_position(g, 10000 + i);
      p.diameter[i] = 0.003;
      total += std::numbers::pi / 6.0 * std::pow(p.diameter[i], 3);
    }
    for (MappingKernel kernel : kKernels) {
      grid::Field eps = g.make_cell_field();
      coupling::Mapper(g, kernel, 3.0).solid_fraction(p, eps);
      double mapped = 0.0;
      for (int k = 0; k < g.n(2); ++k)
        for (int j = 0; j < g.n(1); ++j)
          for (int i = 0; i < g.n(0); ++i) mapped += eps(i, j, k) * g.cell_volume();
      EXPECT_NEAR(mapped, total, 1e-12 * total);
    }
  }
}

TEST(Mapping, DiameterMomentsAreSpreadWithTheWeightsOfTheSolidFraction) {
  // Beetstra's local Sauter mean: m2 = Σ w d², m3 = Σ w d³ per cell. They conserve Σ d² and Σ d³
  // (partition of unity) to round-off, (π/6) m3 / V_cell is ε_p to round-off (the same weights),
  // and with 2 threads they repeat their bits and differ from 1 thread by the summation order.
  for (auto periodic :
       {std::array<bool, 3>{false, false, false}, std::array<bool, 3>{true, false, true}}) {
    const grid::StaggeredGrid g = make_grid(periodic);
    particles::ParticleStore p;
    p.resize(600);
    double sum2 = 0.0, sum3 = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.position[i] = random_position(g, 30000 + i);
      p.diameter[i] = i % 2 == 0 ? 0.002 : 0.003;
      sum2 += p.diameter[i] * p.diameter[i];
      sum3 += p.diameter[i] * p.diameter[i] * p.diameter[i];
    }
    for (MappingKernel kernel : kKernels) {
      std::array<grid::Field, 2> m2, m3;
      for (int threads : {1, 2}) {
        coupling::Mapper m(g, kernel, 3.0);
        m.set_threads(threads);
        coupling::StepStencils st;
        grid::Field eps_p = g.make_cell_field();
        m.stencils(p, st, eps_p);
        grid::Field& f2 = m2[static_cast<std::size_t>(threads - 1)];
        grid::Field& f3 = m3[static_cast<std::size_t>(threads - 1)];
        f2 = g.make_cell_field(5.0);  // overwritten, not added to
        f3 = g.make_cell_field(5.0);
        m.diameter_moments(p, st, f2, f3);
        double mapped2 = 0.0, mapped3 = 0.0;
        for (int k = 0; k < g.n(2); ++k)
          for (int j = 0; j < g.n(1); ++j)
            for (int i = 0; i < g.n(0); ++i) {
              mapped2 += f2(i, j, k);
              mapped3 += f3(i, j, k);
              EXPECT_NEAR(std::numbers::pi / 6.0 * f3(i, j, k) / g.cell_volume(), eps_p(i, j, k),
                          1e-14);
            }
        EXPECT_NEAR(mapped2, sum2, 1e-12 * sum2);
        EXPECT_NEAR(mapped3, sum3, 1e-12 * sum3);
        grid::Field again2 = g.make_cell_field(), again3 = g.make_cell_field();
        m.diameter_moments(p, st, again2, again3);
        EXPECT_EQ(again2.data(), f2.data());
        EXPECT_EQ(again3.data(), f3.data());
      }
      for (std::size_t k = 0; k < m2[0].data().size(); ++k) {
        EXPECT_NEAR(m2[1].data()[k], m2[0].data()[k], 1e-13 * 9e-6);
        EXPECT_NEAR(m3[1].data()[k], m3[0].data()[k], 1e-13 * 2.7e-8);
      }
    }
  }
}

TEST(Mapping, SpreadThenGatherIsTheSameWeights) {
  // A force spread to the faces sums to the force (exact exchange), and gathering a uniform
  // field returns it: the same weights both ways.
  const grid::StaggeredGrid g = make_grid({true, false, false});
  const coupling::Mapper m(g, MappingKernel::smooth, 3.0);
  for (int family = 0; family < 3; ++family) {
    grid::Field f = g.make_face_field(family);
    const Vec3 x = random_position(g, 77 + static_cast<std::uint64_t>(family));
    m.spread(family, x, 0.003, 2.5, f);
    double sum = 0.0;
    const auto e = g.face_extent(family);
    for (int k = 0; k < e[2]; ++k)
      for (int j = 0; j < e[1]; ++j)
        for (int i = 0; i < e[0]; ++i) {
          const std::array<int, 3> ijk = {i, j, k};
          if (g.periodic(family) && ijk[family] == g.n(family)) continue;  // duplicate of face 0
          sum += f(i, j, k);
        }
    EXPECT_NEAR(sum, 2.5, 1e-13);
    grid::Field one = g.make_face_field(family, 1.0);
    EXPECT_NEAR(m.gather(family, x, 0.003, one), 1.0, 1e-13);
  }
}

TEST(Mapping, TrilinearInterpolatesLinearFieldsExactlyInside) {
  const grid::StaggeredGrid g = make_grid({false, false, false});
  const coupling::Mapper m(g, MappingKernel::trilinear, 3.0);
  grid::Field f = g.make_cell_field();
  auto linear = [](const Vec3& x) { return 1.0 + 3.0 * x.x() - 2.0 * x.y() + 5.0 * x.z(); };
  for (int k = 0; k < g.n(2); ++k)
    for (int j = 0; j < g.n(1); ++j)
      for (int i = 0; i < g.n(0); ++i) f(i, j, k) = linear(g.cell_centre(i, j, k));
  for (std::uint64_t s = 0; s < 200; ++s) {
    CounterRng r(9, RngStream::test, s);
    Vec3 x;
    for (int a = 0; a < 3; ++a)
      x[a] = g.h(a) * (0.5 + (g.n(a) - 1) * r.uniform());  // between centres
    EXPECT_NEAR(m.gather(-1, x, 0.002, f), linear(x), 1e-12);
  }
}

namespace {

using NodeWeights = std::map<std::array<int, 3>, double>;

/// The weight of every node of a general stencil, and of a compact one (its two slots of a node
/// summed, nodes of weight 0 left out).
NodeWeights weights_of(const coupling::Stencil& s) {
  NodeWeights out;
  s.for_each([&](int i, int j, int k, double w) { out[{i, j, k}] += w; });
  return out;
}
NodeWeights weights_of(const coupling::CompactStencil& s, int family) {
  NodeWeights out;
  coupling::for_each(s, family, [&](int i, int j, int k, double w) { out[{i, j, k}] += w; });
  std::erase_if(out, [](const auto& e) { return e.second == 0.0; });
  return out;
}

/// Random positions as random_position, then positions exactly on nodes, walls and half cells.
std::vector<Vec3> probe_positions(const grid::StaggeredGrid& g) {
  std::vector<Vec3> out;
  for (std::uint64_t k = 0; k < 1500; ++k) out.push_back(random_position(g, 40000 + k));
  for (int k = 0; k <= 2 * std::max({g.n(0), g.n(1), g.n(2)}); ++k) {
    Vec3 x;
    for (int a = 0; a < 3; ++a) x[a] = std::min(0.5 * k * g.h(a), g.size()[a]);
    out.push_back(x);
    out.push_back(Vec3(x.x(), g.size().y() - x.y(), x.z()));
  }
  return out;
}

}  // namespace

TEST(Mapping, CompactStencilEqualsTheGeneralOneToTheBit) {
  // Trilinear, cube (d_p up to 1.2 h of the finest axis) and smooth at one cell: every node's
  // weight is the general stencil's, bit for bit, in closed and periodic boxes, on collapsed axes
  // and on axes of two cells (one interior face: both nodes fold onto it).
  struct Case {
    std::array<bool, 3> periodic;
    std::array<int, 3> cells;
  };
  const Case cases[] = {{{false, false, false}, {6, 5, 7}},  {{true, true, false}, {6, 5, 7}},
                        {{false, false, false}, {8, 1, 10}}, {{true, false, false}, {2, 2, 3}},
                        {{false, true, true}, {3, 2, 2}},    {{false, false, true}, {1, 4, 1}}};
  for (const Case& c : cases) {
    const grid::StaggeredGrid g = make_grid(c.periodic, c.cells);
    double h_min = 1e9;
    for (int a = 0; a < 3; ++a)
      if (!g.collapsed(a)) h_min = std::min(h_min, g.h(a));
    for (MappingKernel kernel : kKernels) {
      const coupling::Mapper m(g, kernel, 1.0);
      const std::vector<Vec3> xs = probe_positions(g);
      for (std::size_t k = 0; k < xs.size(); ++k) {
        const double d = h_min * (0.2 + 1.0 * static_cast<double>(k % 6) / 5.0);
        ASSERT_TRUE(m.compact_for(d));
        coupling::CompactStencil cs;
        ASSERT_TRUE(m.compact_stencil(xs[k], d, cs));
        for (int family = -1; family < 3; ++family) {
          if (family >= 0 && g.collapsed(family)) continue;
          const coupling::Stencil s = m.stencil(family, xs[k], d);
          EXPECT_EQ(weights_of(cs, family), weights_of(s))
              << "kernel " << static_cast<int>(kernel) << " family " << family << " at "
              << xs[k].transpose() << " cells " << c.cells[0] << c.cells[1] << c.cells[2];
        }
      }
    }
  }
}

TEST(Mapping, StepStencilsTakeTheCompactFormWhereItAppliesAndMapTheSameBits) {
  for (auto periodic :
       {std::array<bool, 3>{false, false, false}, std::array<bool, 3>{true, false, true}}) {
    const grid::StaggeredGrid g = make_grid(periodic);
    particles::ParticleStore p;
    p.resize(700);
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.position[i] = random_position(g, 20000 + i);
      p.diameter[i] = 0.002 + 0.0075 * static_cast<double>(i % 11) / 10.0;  // up to 1.19 h_y
    }
    grid::FaceFields u = g.make_face_fields();
    for (int d = 0; d < 3; ++d)
      for (std::size_t k = 0; k < u[d].data().size(); ++k)
        u[d].data()[k] = std::sin(0.37 * static_cast<double>(k) + d);
    for (MappingKernel kernel : kKernels) {
      for (int threads : {1, 2}) {
        coupling::Mapper m(g, kernel, 3.0);
        m.set_threads(threads);
        coupling::StepStencils st;
        m.stencils(p, st);
        EXPECT_EQ(st.compact, kernel != MappingKernel::smooth);
        grid::Field by_step = g.make_cell_field(), by_particle = g.make_cell_field();
        m.solid_fraction(p, st, by_step);
        m.solid_fraction(p, by_particle);
        if (threads == 1) {
          EXPECT_EQ(by_step.data(), by_particle.data());
        } else {  // per-thread partial sums: another summation order
          for (std::size_t k = 0; k < by_step.data().size(); ++k)
            EXPECT_NEAR(by_step.data()[k], by_particle.data()[k], 1e-13);
        }
        // The stencils and ε_p in one pass: the same stencils and the same bits as two passes
        // (into a field holding something else before).
        coupling::StepStencils fused;
        grid::Field by_fused = g.make_cell_field(7.0);
        m.stencils(p, fused, by_fused);
        EXPECT_EQ(fused.compact, st.compact);
        EXPECT_EQ(by_fused.data(), by_step.data());
        if (st.compact) {
          for (std::size_t i = 0; i < p.size(); ++i)
            for (std::size_t a = 0; a < 6; ++a) {
              EXPECT_EQ(fused.pairs[i][a].node, st.pairs[i][a].node);
              EXPECT_EQ(fused.pairs[i][a].weight, st.pairs[i][a].weight);
            }
        }
        for (std::size_t i = 0; i < p.size(); i += 7) {
          const Vec3 general(m.gather(0, p.position[i], p.diameter[i], u[0]),
                             m.gather(1, p.position[i], p.diameter[i], u[1]),
                             m.gather(2, p.position[i], p.diameter[i], u[2]));
          EXPECT_EQ(m.velocity(u, p.position[i], p.diameter[i]), general);
        }
      }
    }
    // A cube wider than a cell takes the general form.
    p.diameter[3] = 0.015;
    coupling::StepStencils st;
    coupling::Mapper(g, MappingKernel::cube, 3.0).stencils(p, st);
    EXPECT_FALSE(st.compact);
    EXPECT_EQ(st.general.size(), p.size());
  }
}

TEST(Mapping, VoidFractionIsClippedAndCounted) {
  const grid::StaggeredGrid g = make_grid({false, false, false}, {2, 2, 2});
  grid::Field eps_p = g.make_cell_field(0.2), eps_f = g.make_cell_field();
  eps_p(1, 1, 1) = 0.75;
  eps_p(0, 1, 0) = 0.71;
  EXPECT_EQ(coupling::void_fraction(eps_p, 0.3, eps_f), 2);
  EXPECT_DOUBLE_EQ(eps_f(1, 1, 1), 0.3);
  EXPECT_DOUBLE_EQ(eps_f(0, 0, 0), 0.8);
}

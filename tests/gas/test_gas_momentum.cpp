// The gas side's momentum budget per step (issue 5: "momentum balance of gas + particles + walls
// closes per step to round-off"), GasStepStats::momentum (GasMomentumBudget).
//   - Conservative convection (the default), constant density: change = boundary impulses +
//     pressure_solids + gravity + drag to round-off, residual() <= 1e-14 scale, where `scale` is
//     the sum of |contribution| (V |M u| of both levels included, which sets the round-off of the
//     change itself): each contribution carries a few ulps, summed over a few hundred faces
//     (random-walk growth; measured 7e-17 .. 2e-16 of scale, <= 2e-14 of the largest term).
//   - The advective form (conservative_convection = false) and the ideal gas do not conserve: the
//     budget names the cause, continuity_defect, and the tests check that it is what the header
//     says (bounded by the projection's mass residual while eps_f is steady; the face second time
//     difference of eps_f rho when eps_f moves; psi p' u for the ideal gas), and that
//     unexplained() = residual() - continuity_defect is round-off (same bound).
// Each test prints the measured ratios (residual and defect relative to the largest term).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "gas_test_params.hpp"
#include "spoutdem/gas/gas_solver.hpp"
#include "spoutdem/geometry/vessel.hpp"

using namespace spoutdem;
using namespace spoutdem::gas;
using grid::FaceFields;
using grid::Field;
using grid::GridSpec;
using grid::StaggeredGrid;

namespace {

constexpr double kPi = std::numbers::pi;

struct Phase {
  Field eps_old, eps_new;
  FaceFields beta, vp;
  explicit Phase(const StaggeredGrid& g, double eps = 1.0, double b = 0.0)
      : eps_old(g.make_cell_field(eps)),
        eps_new(g.make_cell_field(eps)),
        beta(g.make_face_fields(b)),
        vp(g.make_face_fields(0.0)) {}
  GasStepInput input() const {
    return {.eps_old = eps_old, .eps_new = eps_new, .beta = beta, .particle_velocity = vp};
  }
};

/// Largest |entry| of the budget's terms (change and every force) over the three components.
double largest_term(const GasMomentumBudget& b) {
  double m = 0.0;
  for (int d = 0; d < 3; ++d) {
    m = std::max({m, std::abs(b.change[d]), std::abs(b.pressure_solids[d]), std::abs(b.gravity[d]),
                  std::abs(b.drag[d])});
    for (const auto& s : b.sides)
      m = std::max({m, std::abs(s.pressure[d]), std::abs(s.stress[d]), std::abs(s.convection[d])});
  }
  return m;
}

/// The worst ratios over the steps of a run.
struct Worst {
  double unexplained_scale = 0, unexplained_largest = 0, residual_largest = 0, defect_largest = 0;
  void add(const GasMomentumBudget& b) {
    const double l = largest_term(b);
    for (int d = 0; d < 3; ++d) {
      if (b.scale[d] > 0)
        unexplained_scale = std::max(unexplained_scale, std::abs(b.unexplained()[d]) / b.scale[d]);
      unexplained_largest = std::max(unexplained_largest, std::abs(b.unexplained()[d]) / l);
      residual_largest = std::max(residual_largest, std::abs(b.residual()[d]) / l);
      defect_largest = std::max(defect_largest, std::abs(b.continuity_defect[d]) / l);
    }
  }
  void print(const char* what) const {
    std::printf(
        "%s: |unexplained|/scale %.2e, /largest term %.2e; |residual|/largest %.2e, "
        "|continuity_defect|/largest %.2e\n",
        what, unexplained_scale, unexplained_largest, residual_largest, defect_largest);
  }
};

/// The round-off bound on the accounting (see the top of the file): unexplained(), which is
/// residual() itself where continuity_defect is 0.
void expect_closed(const GasMomentumBudget& b, int step) {
  for (int d = 0; d < 3; ++d)
    EXPECT_LE(std::abs(b.unexplained()[d]), 1e-14 * b.scale[d] + 1e-300)
        << "step " << step << " component " << d;
}

/// Calls f(d, i, j, k) for every face with an unknown (the solver's ranges: walls and the inflow
/// face carry none, the outlet face does, a periodic axis has n faces).
template <class F>
void for_each_unknown(const StaggeredGrid& g, F&& f) {
  for (int d = 0; d < 3; ++d) {
    const int nd = g.n(d);
    int lo = 1, hi = d == 2 ? nd : nd - 1;
    if (g.periodic(d)) lo = 0, hi = nd - 1;
    if (!g.periodic(d) && d < 2 && nd == 1) continue;
    std::array<int, 3> ext = g.cells();
    for (int k = 0; k < ext[2] + (d == 2); ++k)
      for (int j = 0; j < ext[1] + (d == 1); ++j)
        for (int i = 0; i < ext[0] + (d == 0); ++i) {
          const std::array<int, 3> p = {i, j, k};
          if (p[d] < lo || p[d] > hi) continue;
          f(d, i, j, k);
        }
  }
}

/// A box with walls in x and y and periodic in z (the solver's z is periodic or floor + outlet).
StaggeredGrid wall_box(int nx, int ny, int nz) {
  return StaggeredGrid(GridSpec{
      .cells = {nx, ny, nz}, .size_m = Vec3(0.04, 0.02, 0.05), .periodic = {false, false, true}});
}

}  // namespace

// (i) Closed box (walls in x and y, periodic z: the solver has no wall in z), no particles, tilted
// gravity, the gas starting in a vortex from a discrete stream function (div u = 0 to round-off).
// The change must be gravity + the walls' pressure, stress and half-cell convection. Conservative
// form: to round-off (measured 1.5e-16 of scale, 6e-15 of the largest term). Advective form: the
// continuity defect must be bounded by the previous projection's mass residual,
//   |defect_d| <= dt V |u^n_d|_2 |D|_2,  |D|_2 = sqrt(N) rho rms_cell_imbalance (previous step),
// since the control volume's mass-flux divergence is the mean of its two cells' (Cauchy-Schwarz)
// (measured: defect 2.7e-13 of the largest term at pressure tolerance 1e-10).
class ClosedBox : public ::testing::TestWithParam<bool> {};

TEST_P(ClosedBox, ClosesWithWallForcesAndGravity) {
  const bool conservative = GetParam();
  const int nx = 8, ny = 4, nz = 10;
  const StaggeredGrid grid = wall_box(nx, ny, nz);
  const double rho = 1.2;
  GasSolver solver(grid, test::gas_params([&](GasParams& gp) {
                     gp.density_kg_m3 = rho;
                     gp.viscosity_Pa_s = 1e-3;
                     gp.pressure_tolerance = 1e-10;
                     gp.gravity_m_s2 = Vec3(-3.0, 1.0, -9.81);
                     gp.conservative_convection = conservative;
                     gp.momentum_budget = true;
                   }));
  const Phase phase(grid);
  const double hx = grid.h(0), hz = grid.h(2);
  const auto psi = [&](int i, int j, int k) {  // zero on the x walls, periodic in z
    const double sx = std::sin(kPi * i * hx / 0.04);
    return 0.02 * sx * sx * (1.0 + 0.5 * std::sin(2 * kPi * k * hz / 0.05)) * (1.0 + 0.1 * j);
  };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i <= nx; ++i)
        solver.velocity(0)(i, j, k) = (psi(i, j, k + 1) - psi(i, j, k)) / hz;
      for (int i = 0; i < nx; ++i)
        solver.velocity(2)(i, j, k) = -(psi(i + 1, j, k) - psi(i, j, k)) / hx;
    }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) solver.velocity(2)(i, j, nz) = solver.velocity(2)(i, j, 0);
  Worst worst;
  const double dt = 0.5 * solver.stable_dt(0.5), vol = grid.cell_volume();
  double rms_prev = 0.0;  // the start is solenoidal to round-off
  for (int s = 0; s < 60; ++s) {
    Vec3 u_norm2 = Vec3::Zero();
    for_each_unknown(grid, [&](int d, int i, int j, int k) {
      u_norm2[d] += solver.velocity(d)(i, j, k) * solver.velocity(d)(i, j, k);
    });
    const GasStepStats st = solver.step(dt, phase.input());
    ASSERT_TRUE(st.momentum.has_value());
    const GasMomentumBudget& b = *st.momentum;
    expect_closed(b, s);
    if (conservative) {
      EXPECT_EQ(b.continuity_defect, Vec3::Zero());
    } else {
      const double d_norm = std::sqrt(double(grid.cell_count())) * rho * rms_prev;
      for (int d = 0; d < 3; ++d)
        EXPECT_LE(std::abs(b.continuity_defect[d]),
                  dt * vol * std::sqrt(u_norm2[d]) * d_norm + 1e-14 * b.scale[d])
            << "step " << s;
    }
    // No particles, no drag, no inflow; the walls are at x and y only.
    EXPECT_EQ(b.drag, Vec3::Zero());
    EXPECT_EQ(b.pressure_solids, Vec3::Zero());
    // The periodic z sides cancel to round-off; pressure acts only through the x and y sides.
    EXPECT_NEAR(b.sides[4].stress[0] + b.sides[5].stress[0], 0.0, 1e-14 * b.scale[0]);
    EXPECT_NEAR(b.sides[4].convection[2] + b.sides[5].convection[2], 0.0, 1e-14 * b.scale[2]);
    EXPECT_EQ(b.sides[0].pressure[1], 0.0);
    EXPECT_EQ(b.pressure_boundary()[2], 0.0);
    // Free fall along z: only the x and y walls' shear holds the gas back.
    EXPECT_NEAR(b.change[2], b.gravity[2] + b.stress_boundary()[2] + b.continuity_defect[2],
                1e-14 * b.scale[2]);
    worst.add(b);
    rms_prev = st.rms_cell_imbalance_s;
  }
  worst.print(conservative ? "closed box, conservative" : "closed box, advective");
}
INSTANTIATE_TEST_SUITE_P(GasMomentum, ClosedBox, ::testing::Bool());

// (ii) Prescribed drag: the box of (i) from rest with eps_f varying in space (0.55 .. 0.95, steady)
// and beta (20 .. 220 kg/(m^3 s)) and v_p (a swirl up to 0.3 m/s) on every face family. The drag
// term must be sum beta V (v_p - u^{n+1}) dt with the gas's u^{n+1} (computed here from the
// solver's velocities after the step), and the part of -eps_f grad p that is not a boundary term,
// pressure_solids = sum V (1 - eps_f) grad p dt, must appear. Measured: drag equal to 1e-16,
// residual 2e-16 of scale (4e-15 of the largest term).
TEST(GasMomentum, PrescribedDragIsTheExchangeImpulse) {
  const int nx = 8, ny = 4, nz = 10;
  const StaggeredGrid grid = wall_box(nx, ny, nz);
  GasSolver solver(grid, test::gas_params([&](GasParams& gp) {
                     gp.density_kg_m3 = 1.2;
                     gp.viscosity_Pa_s = 1.8e-5;
                     gp.pressure_tolerance = 1e-10;
                     gp.gravity_m_s2 = Vec3(0, 0, -9.81);
                     gp.momentum_budget = true;
                   }));
  Phase phase(grid);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const Vec3 c = grid.cell_centre(i, j, k);
        phase.eps_old(i, j, k) = phase.eps_new(i, j, k) =
            0.75 + 0.2 * std::sin(2 * kPi * c.x() / 0.04) * std::cos(2 * kPi * c.z() / 0.05);
      }
  for (int d = 0; d < 3; ++d) {
    const auto& ext = phase.beta[d].interior();
    for (int k = 0; k < ext[2]; ++k)
      for (int j = 0; j < ext[1]; ++j)
        for (int i = 0; i < ext[0]; ++i) {
          const Vec3 r = grid.face_centre(d, i, j, k);
          const double sx = std::sin(2 * kPi * r.x() / 0.04), sz = std::sin(2 * kPi * r.z() / 0.05);
          phase.beta[d](i, j, k) = 120.0 + 100.0 * sx * sz;
          phase.vp[d](i, j, k) = d == 0 ? 0.3 * sz : d == 1 ? 0.05 : 0.3 * sx;
        }
  }
  Worst worst;
  const double dt = 2e-4, vol = grid.cell_volume();
  for (int s = 0; s < 40; ++s) {
    const GasStepStats st = solver.step(dt, phase.input());
    ASSERT_TRUE(st.momentum.has_value());
    const GasMomentumBudget& b = *st.momentum;
    expect_closed(b, s);
    Vec3 drag = Vec3::Zero(), mag = Vec3::Zero();
    for_each_unknown(grid, [&](int d, int i, int j, int k) {
      const double x =
          phase.beta[d](i, j, k) * vol * (phase.vp[d](i, j, k) - solver.velocity(d)(i, j, k)) * dt;
      drag[d] += x;
      mag[d] += std::abs(x);
    });
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(b.drag[d], drag[d], 1e-14 * mag[d]) << "step " << s;
    EXPECT_GT(b.pressure_solids.norm(), 0.0);
    worst.add(b);
  }
  worst.print("prescribed drag");
}

// (ii b) eps_f moving (a void-fraction wave travelling through the box, amplitude 0.2, period
// 0.02 s), drag towards v_p = 0.2 m/s up. Conservative form: closes to round-off (measured 7e-17
// of scale). Advective form: the momentum change holds the continuity defect, which the test
// predicts independently,
//   defect ~= sum_f V u_f^n rho (eps^{n+1} - 2 eps^n + eps^{n-1})_face
// (the old mass fluxes satisfy the previous step's continuity, not this step's): measured 5e-2 of
// the largest term per step, matching the prediction to 1e-14 of it at pressure tolerance 1e-12.
class MovingVoidFraction : public ::testing::TestWithParam<bool> {};

TEST_P(MovingVoidFraction, DefectIsTheSecondDifferenceOfEpsInTheAdvectiveForm) {
  const bool conservative = GetParam();
  const int nx = 8, ny = 4, nz = 10;
  const StaggeredGrid grid = wall_box(nx, ny, nz);
  const double rho = 1.2;
  GasSolver solver(grid, test::gas_params([&](GasParams& gp) {
                     gp.density_kg_m3 = rho;
                     gp.viscosity_Pa_s = 1.8e-5;
                     gp.pressure_tolerance = 1e-12;
                     gp.gravity_m_s2 = Vec3(0, 0, -9.81);
                     gp.conservative_convection = conservative;
                     gp.momentum_budget = true;
                   }));
  Phase phase(grid, 1.0, 50.0);
  for (int d = 0; d < 3; ++d) phase.vp[d].fill(d == 2 ? 0.2 : 0.0);
  const auto set_eps = [&](Field& f, double t) {
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const Vec3 c = grid.cell_centre(i, j, k);
          f(i, j, k) = 0.75 + 0.2 * std::sin(2 * kPi * c.x() / 0.04) *
                                  std::cos(2 * kPi * (c.z() / 0.05 - t / 0.02));
        }
  };
  const double dt = 2e-4, vol = grid.cell_volume();
  set_eps(phase.eps_new, 0.0);
  Field eps_prev = phase.eps_new;  // eps^{n-1}
  Worst worst;
  double worst_prediction = 0.0;
  for (int s = 0; s < 60; ++s) {
    phase.eps_old = phase.eps_new;
    set_eps(phase.eps_new, (s + 1) * dt);
    // The prediction from u^n and the face second difference (face = mean of the two cells).
    Vec3 predicted = Vec3::Zero();
    for_each_unknown(grid, [&](int d, int i, int j, int k) {
      std::array<int, 3> l = {i, j, k};
      l[d] -= 1;
      if (l[d] < 0) l[d] += grid.n(d);
      const auto d2 = [&](int a, int b, int c) {
        return phase.eps_new(a, b, c) - 2 * phase.eps_old(a, b, c) + eps_prev(a, b, c);
      };
      const double d2f = 0.5 * (d2(i, j, k) + d2(l[0], l[1], l[2]));
      predicted[d] += vol * solver.velocity(d)(i, j, k) * rho * d2f;
    });
    const GasStepStats st = solver.step(dt, phase.input());
    ASSERT_TRUE(st.momentum.has_value());
    const GasMomentumBudget& b = *st.momentum;
    expect_closed(b, s);
    const double l = largest_term(b);
    for (int d = 0; d < 3; ++d)
      worst_prediction =
          std::max(worst_prediction,
                   std::abs(b.continuity_defect[d] - (conservative ? 0.0 : predicted[d])) / l);
    worst.add(b);
    eps_prev = phase.eps_old;
  }
  worst.print(conservative ? "moving eps_f, conservative" : "moving eps_f, advective");
  std::printf("  |defect - predicted|/largest %.2e\n", worst_prediction);
  EXPECT_LT(worst_prediction, 1e-8);
  if (conservative)
    EXPECT_EQ(worst.defect_largest, 0.0);
  else
    EXPECT_GT(worst.defect_largest, 1e-3);  // the advective form's share is not round-off here
}
INSTANTIATE_TEST_SUITE_P(GasMomentum, MovingVoidFraction, ::testing::Bool());

// (iii) Inflow and outflow: the 2-D column of MassConservation (spout slot 5 m/s, distributor
// 0.5 m/s, ramped over 2 ms; eps_f = 0.8, beta = 30), constant density and the ideal gas. The floor
// and the outlet carry momentum in and out. Constant density: closes to round-off (measured
// 2e-16 of scale, 2e-14 of the largest term). Ideal gas: the defect is the momentum of the
// density change that the update (at rho^n) does not see, sum_f V eps_f psi p'_f u^{n+1},
// predicted here from the pressures before and after the step: measured 1.3e-2 of the largest
// term while the inflow ramps (and the pressure with it), matching the prediction to 4e-15 of it.
class MomentumInflowOutflow : public ::testing::TestWithParam<DensityModel> {};

TEST_P(MomentumInflowOutflow, FloorAndOutletFluxes) {
  const bool ideal = GetParam() == DensityModel::ideal_gas;
  const geometry::Vessel vessel = test::vessel_with_spout(0.06, 0.005, 0.12, 0.01, 0.005, 0.03);
  const StaggeredGrid grid(vessel, std::array<int, 3>{12, 1, 24});
  GasSolver solver(grid, test::gas_params([&](GasParams& gp) {
                     gp.density_model = GetParam();
                     gp.background_velocity_m_s = 0.5;
                     gp.spout_velocity_m_s = 5.0;
                     gp.ramp_time_s = 2e-3;
                     gp.pressure_tolerance = 1e-10;
                     gp.momentum_budget = true;
                   }));
  const double eps = 0.8, psi = 0.028964 / (8.314462618 * 293.15), vol = grid.cell_volume();
  const Phase phase(grid, eps, 30.0);
  Worst worst;
  double worst_prediction = 0.0;
  GasMomentumBudget last;
  for (int s = 0; s < 100; ++s) {
    const Field p_old = solver.pressure();
    const GasStepStats st = solver.step(2e-4, phase.input());
    ASSERT_TRUE(st.momentum.has_value());
    const GasMomentumBudget& b = *st.momentum;
    expect_closed(b, s);
    if (ideal) {
      Vec3 predicted = Vec3::Zero();
      const int nz = grid.n(2);
      for_each_unknown(grid, [&](int d, int i, int j, int k) {
        std::array<int, 3> r = {i, j, std::min(k, nz - 1)}, l = {i, j, k};  // outlet: even ghost
        l[d] -= 1;
        if (d == 2 && k == nz) l[2] = nz - 1;
        const auto dp = [&](const std::array<int, 3>& c) {
          return solver.pressure()(c[0], c[1], c[2]) - p_old(c[0], c[1], c[2]);
        };
        predicted[d] += vol * eps * psi * 0.5 * (dp(r) + dp(l)) * solver.velocity(d)(i, j, k);
      });
      for (int d = 0; d < 3; ++d)
        worst_prediction = std::max(
            worst_prediction, std::abs(b.continuity_defect[d] - predicted[d]) / largest_term(b));
    } else {
      EXPECT_EQ(b.continuity_defect, Vec3::Zero());
    }
    worst.add(b);
    last = b;
  }
  worst.print(ideal ? "inflow/outflow, ideal gas" : "inflow/outflow");
  if (ideal) std::printf("  |defect - predicted|/largest %.2e\n", worst_prediction);
  EXPECT_GT(last.sides[4].convection[2], 0.0);  // up through the floor
  EXPECT_LT(last.sides[5].convection[2], 0.0);  // out through the top
  EXPECT_LT(worst_prediction, 1e-9);
}
INSTANTIATE_TEST_SUITE_P(GasMomentum, MomentumInflowOutflow,
                         ::testing::Values(DensityModel::constant, DensityModel::ideal_gas));

// (iii b) The steady frozen porous column (FrozenPorousBedPressureDrop: eps_f = 0.4, uniform
// beta, u = U/eps_f, no gravity): the terms mean what they say. The floor brings in
// dt A rho U (U/eps) of z-momentum and the outlet takes the same out; the pressure drop over the
// column times its area (the sides' pressure) is the force on gas and solids together, the gas
// keeps eps_f of it and pressure_solids = -(1 - eps_f) of it goes to the solids; what the gas
// keeps balances the drag; nothing changes. The state is steady to round-off after 200 steps (each
// step's pressure solve removes the last one's defect: FrozenPorousBedPressureDrop, the same
// column at β = 1487, is at 6e-15 from the fourth step on) and the budget's sums run over the
// column's 160 cells, so the terms match to round-off (measured 0, 0, 3.3e-15 and 0 of the drag,
// 2.2e-15 of the drop for the solids' share); tolerance 1e-12 (300x).
TEST(GasMomentum, SteadyPorousColumnBalance) {
  const double eps = 0.4, rho = 1.2, U = 1.0, beta = 1500.0, dt = 1e-4;
  const int nz = 40;
  const StaggeredGrid grid(GridSpec{
      .cells = {2, 2, nz}, .size_m = Vec3(0.01, 0.01, 0.2), .periodic = {true, true, false}});
  GasSolver solver(grid, test::gas_params([&](GasParams& gp) {
                     gp.density_kg_m3 = rho;
                     gp.viscosity_Pa_s = 1.8e-5;
                     gp.outlet_pressure_Pa = 1e5;
                     gp.background_velocity_m_s = U;
                     gp.gravity_m_s2 = Vec3::Zero();
                   }));
  const Phase phase(grid, eps, beta);
  for (int s = 0; s < 200; ++s) solver.step(dt, phase.input());
  solver.set_momentum_budget(true);
  const GasStepStats st = solver.step(dt, phase.input());
  ASSERT_TRUE(st.momentum.has_value());
  const GasMomentumBudget& b = *st.momentum;
  expect_closed(b, 0);
  const double inflow = dt * 0.01 * 0.01 * rho * U * (U / eps);
  const double kSteady = 1e-12;  // round-off, see above
  EXPECT_NEAR(b.sides[4].convection[2], inflow, kSteady * inflow);
  EXPECT_NEAR(b.sides[5].convection[2], -inflow, kSteady * inflow);
  const double drop = b.pressure_boundary()[2];
  EXPECT_NEAR(b.pressure_solids[2], -(1.0 - eps) * drop, kSteady * drop);
  EXPECT_NEAR(drop + b.pressure_solids[2], -b.drag[2], kSteady * std::abs(b.drag[2]));
  EXPECT_NEAR(b.change[2], 0.0, kSteady * std::abs(b.drag[2]));
  std::printf("porous column: inflow %.4e N s, drag %.4e, pressure sides %.4e, solids %.4e\n",
              b.sides[4].convection[2], b.drag[2], drop, b.pressure_solids[2]);
}

// The budget only reads: a run with it on is bit for bit the run with it off (both forms, both
// density models), and off by default there is none.
TEST(GasMomentum, BudgetDoesNotChangeTheSolution) {
  const geometry::Vessel vessel = test::vessel_with_spout(0.06, 0.01, 0.12, 0.01, 0.01, 0.03);
  const StaggeredGrid grid(vessel, std::array<int, 3>{12, 2, 24});
  const Phase phase(grid, 0.8, 20.0);
  const auto run = [&](bool on, DensityModel model, bool conservative) {
    GasSolver solver(grid, test::gas_params([&](GasParams& gp) {
                       gp.density_model = model;
                       gp.background_velocity_m_s = 1.0;
                       gp.spout_velocity_m_s = 20.0;
                       gp.ramp_time_s = 0.01;
                       gp.conservative_convection = conservative;
                     }));
    solver.set_momentum_budget(on);
    for (int s = 0; s < 30; ++s) {
      const GasStepStats st = solver.step(1e-4, phase.input());
      EXPECT_EQ(st.momentum.has_value(), on);
    }
    return solver;
  };
  for (const auto model : {DensityModel::constant, DensityModel::ideal_gas})
    for (const bool conservative : {true, false}) {
      const GasSolver off = run(false, model, conservative), on = run(true, model, conservative);
      for (int d = 0; d < 3; ++d) EXPECT_EQ(on.velocity(d).data(), off.velocity(d).data());
      EXPECT_EQ(on.pressure().data(), off.pressure().data());
    }
  EXPECT_FALSE(GasParams{}.momentum_budget);
  EXPECT_TRUE(GasParams{}.conservative_convection);
}

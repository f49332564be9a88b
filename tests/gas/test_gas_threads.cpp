// The gas step on threads (issue 10): GasSolver::set_threads splits the predictor, the pressure
// equation's assembly and the multigrid-preconditioned CG into fixed per-thread chunks, and every
// sum adds per-thread partials in thread order. So a thread count repeats its own bits, and
// another count differs only by the order of those sums: round-off, far below what the pressure
// tolerance allows two converged solves to differ by.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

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

/// What a run leaves: the solver's state and the last step's statistics.
struct Result {
  std::array<std::vector<double>, 3> u;
  std::vector<double> p, dp;    ///< pressure, the last step's correction p'
  std::vector<int> iterations;  ///< CG iterations of every step
  /// Diagnostics (sums over the cells) of every step.
  std::vector<double> rms_imbalance, storage;
};

/// A scene: a grid, its parameters and the particle side of each step.
struct Scene {
  StaggeredGrid grid;
  GasParams params;
  int steps;
  double dt;
  /// eps_f at time t (cell centres, interior; the solver fills the ghosts).
  std::function<double(const Vec3&, double)> eps;
  double beta;  ///< uniform drag coefficient (kg/(m^3 s))
  bool moving_particles;
};

/// threads = 0: the solver as constructed (set_threads never called).
Result run(const Scene& s, int threads) {
  GasSolver solver(s.grid, s.params);
  if (threads > 0) solver.set_threads(threads);
  Field eps_old = s.grid.make_cell_field(1.0), eps_new = s.grid.make_cell_field(1.0);
  FaceFields beta = s.grid.make_face_fields(s.beta), vp = s.grid.make_face_fields(0.0);
  if (s.moving_particles)
    for (int d = 0; d < 3; ++d)
      for (std::size_t i = 0; i < vp[d].data().size(); ++i)
        vp[d].data()[i] = 0.2 * std::sin(0.37 * static_cast<double>(i) + d);
  const auto& n = s.grid.cells();
  const auto set_eps = [&](Field& f, double t) {
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) f(i, j, k) = s.eps(s.grid.cell_centre(i, j, k), t);
  };
  set_eps(eps_new, 0.0);
  Result r;
  for (int step = 0; step < s.steps; ++step) {
    eps_old = eps_new;
    set_eps(eps_new, (step + 1) * s.dt);
    const GasStepStats st = solver.step(
        s.dt, {.eps_old = eps_old, .eps_new = eps_new, .beta = beta, .particle_velocity = vp});
    EXPECT_TRUE(st.pressure.converged);
    r.iterations.push_back(st.pressure.iterations);
    r.rms_imbalance.push_back(st.rms_cell_imbalance_s);
    r.storage.push_back(st.storage_kg_s);
  }
  for (int d = 0; d < 3; ++d) r.u[static_cast<std::size_t>(d)] = solver.velocity(d).data();
  r.p = solver.pressure().data();
  r.dp = solver.pressure_correction();
  return r;
}

/// The flat bed of docs/model.md §11 (30 x 3 x 200 cells, 18 000: large enough that every threaded
/// loop of the fine level forks), the 40 m/s jet starting up, no particles.
Scene flat_bed_jet(Smoother smoother) {
  const geometry::Vessel vessel = test::vessel_with_spout(0.154, 0.014, 1.0, 0.014, 0.014, 0.077);
  return Scene{.grid = StaggeredGrid(vessel, std::array<int, 3>{30, 3, 200}),
               .params = test::gas_params([&](GasParams& gp) {
                 gp.background_velocity_m_s = 2.0;
                 gp.spout_velocity_m_s = 40.0;
                 gp.smoother = smoother;
               }),
               .steps = 30,
               .dt = 1e-4,
               .eps = [](const Vec3&, double) { return 1.0; },
               .beta = 0.0,
               .moving_particles = false};
}

/// A bubble of solids rising through a 3-D column (24 x 4 x 48 cells) with drag on moving
/// particles and the ideal gas (the compressibility on the diagonal), as MassConservation.
Scene ideal_gas_bubble() {
  const geometry::Vessel vessel = test::vessel_with_spout(0.06, 0.01, 0.12, 0.01, 0.005, 0.03);
  return Scene{.grid = StaggeredGrid(vessel, std::array<int, 3>{24, 4, 48}),
               .params = test::gas_params([&](GasParams& gp) {
                 gp.density_model = DensityModel::ideal_gas;
                 gp.background_velocity_m_s = 0.5;
                 gp.spout_velocity_m_s = 5.0;
                 gp.pressure_tolerance = 1e-10;
               }),
               .steps = 30,
               .dt = 2e-4,
               .eps =
                   [](const Vec3& r, double t) {
                     const double zc = 0.03 + 0.5 * t, dx = r.x() - 0.03, dz = r.z() - zc;
                     return 1.0 - 0.4 * std::exp(-(dx * dx + dz * dz) / (0.012 * 0.012));
                   },
               .beta = 50.0,
               .moving_particles = true};
}

/// Periodic in y and z, walls in x, no outlet (32 x 5 x 27 cells): the singular system (the mean of
/// the right-hand side removed); gravity along z against drag on moving particles in a frozen
/// porous eps_f, upwind convection in the advective form.
Scene periodic_porous(Smoother smoother) {
  return Scene{
      .grid = StaggeredGrid(GridSpec{.cells = {32, 5, 27},
                                     .size_m = Vec3(0.01, 0.002, 0.008),
                                     .periodic = {false, true, true}}),
      .params = test::gas_params([&](GasParams& gp) {
        gp.convection = ConvectionScheme::upwind;
        gp.smoother = smoother;
        gp.conservative_convection = false;
      }),
      .steps = 30,
      .dt = 1e-4,
      .eps = [](const Vec3& r,
                double) { return 0.7 + 0.2 * std::sin(900 * r.x() + 2000 * r.y() + 700 * r.z()); },
      .beta = 10.0,
      .moving_particles = true};
}

/// Both smoothers: the multicolour one is threaded; on the periodic grid (5 and 27 cells along
/// the periodic axes) it needs a third colour.
std::vector<Scene> scenes() {
  return {flat_bed_jet(Smoother::gauss_seidel), flat_bed_jet(Smoother::multicolour),
          ideal_gas_bubble(), periodic_porous(Smoother::gauss_seidel),
          periodic_porous(Smoother::multicolour)};
}

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

/// max |a - b| / scale.
double max_difference(const std::vector<double>& a, const std::vector<double>& b, double scale) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return scale > 0.0 ? d / scale : d;
}

/// Every scene run once on one thread and twice on two (shared by the tests below).
struct Runs {
  Scene scene;
  Result one, two, two_again;
};
const std::vector<Runs>& runs() {
  static const std::vector<Runs> r = [] {
    std::vector<Runs> out;
    for (Scene& s : scenes()) {
      Result one = run(s, 1), two = run(s, 2), again = run(s, 2);
      out.push_back({std::move(s), std::move(one), std::move(two), std::move(again)});
    }
    return out;
  }();
  return r;
}

}  // namespace

TEST(GasThreads, TwoThreadsRepeatTheirBits) {
  for (const Runs& r : runs()) {
    const Result &a = r.two, &b = r.two_again;
    for (std::size_t d = 0; d < 3; ++d) EXPECT_EQ(a.u[d], b.u[d]);
    EXPECT_EQ(a.p, b.p);
    EXPECT_EQ(a.dp, b.dp);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_EQ(a.rms_imbalance, b.rms_imbalance);
    EXPECT_EQ(a.storage, b.storage);
  }
}

// One and two threads differ only in the order of sums: the CG's dot products (each differs by
// ~1e-16 relative) and the diagnostics'. Through the CG's step lengths they move the iterates by
// round-off, which the steps carry on (the TVD limiter's switches amplify a little): measured up
// to 3.2e-12 of a field's scale (the 40 m/s jet's start-up). The bound, 1e-10, is 30x above that
// and 100x below the pressure tolerance (1e-8 relative residual), the size of what an extra or
// missing CG iteration would change; the iteration counts must be the same outright. Pressures
// on the gauge scale max |p - p_out|; the correction p' on the larger of that and its own: p is
// absolute (1e5 Pa), so its round-off, 1 ulp = 1.5e-11 Pa, enters the ideal gas's density and
// through it p', whose own scale may be far smaller than the gauge pressure.
TEST(GasThreads, TwoThreadsAgreeWithOneToRoundOff) {
  for (const Runs& r : runs()) {
    const Scene& s = r.scene;
    const Result &one = r.one, &two = r.two;
    EXPECT_EQ(one.iterations, two.iterations);
    double du = 0.0;
    for (std::size_t d = 0; d < 3; ++d)
      du = std::max(du, max_difference(one.u[d], two.u[d], max_abs(one.u[d])));
    double gauge = 0.0;
    for (double p : one.p) gauge = std::max(gauge, std::abs(p - s.params.outlet_pressure_Pa));
    const double dp = max_difference(one.p, two.p, gauge);
    const double dc = max_difference(one.dp, two.dp, std::max(gauge, max_abs(one.dp)));
    std::printf(
        "%d x %d x %d cells, %s, %d steps: 1 vs 2 threads, max |du|/max|u| %.2e, "
        "max |dp|/max|p - p_out| %.2e, last p' %.2e\n",
        s.grid.n(0), s.grid.n(1), s.grid.n(2),
        s.params.smoother == Smoother::multicolour ? "multicolour" : "Gauss-Seidel", s.steps, du,
        dp, dc);
    EXPECT_LT(du, 1e-10);
    EXPECT_LT(dp, 1e-10);
    EXPECT_LT(dc, 1e-10);
  }
}
// One thread is the default, and set_threads(1) is that serial step, bit for bit (that it is
// also the step as it was before threads existed was checked by comparing dumped fields).
TEST(GasThreads, OneThreadIsTheDefault) {
  const Scene s = ideal_gas_bubble();
  GasSolver solver(s.grid, s.params);
  EXPECT_EQ(solver.threads(), 1);
  solver.set_threads(0);
  EXPECT_EQ(solver.threads(), 1);
  const Result a = run(s, 0), b = run(s, 1);
  for (std::size_t d = 0; d < 3; ++d) EXPECT_EQ(a.u[d], b.u[d]);
  EXPECT_EQ(a.p, b.p);
}

// The multicolour smoother against the lexicographic one on the flat-bed jet (one thread): the
// same CG iterations in 3-D (within one a step), and the same flow to what the pressure
// tolerance (1e-8 relative residual) lets two converged solutions differ by.
TEST(GasThreads, MulticolourSmootherMatchesGaussSeidel) {
  const Runs& gs = runs()[0];
  const Runs& mc = runs()[1];
  ASSERT_EQ(gs.scene.params.smoother, Smoother::gauss_seidel);
  ASSERT_EQ(mc.scene.params.smoother, Smoother::multicolour);
  double it_gs = 0, it_mc = 0;
  for (std::size_t i = 0; i < gs.one.iterations.size(); ++i) {
    EXPECT_NEAR(gs.one.iterations[i], mc.one.iterations[i], 1) << "step " << i;
    it_gs += gs.one.iterations[i];
    it_mc += mc.one.iterations[i];
  }
  double du = 0.0;
  for (std::size_t d = 0; d < 3; ++d)
    du = std::max(du, max_difference(gs.one.u[d], mc.one.u[d], max_abs(gs.one.u[d])));
  std::printf(
      "flat-bed jet: CG iterations per step Gauss-Seidel %.2f, multicolour %.2f; "
      "max |du|/max|u| %.2e\n",
      it_gs / gs.one.iterations.size(), it_mc / mc.one.iterations.size(), du);
  EXPECT_LT(du, 1e-6);
}

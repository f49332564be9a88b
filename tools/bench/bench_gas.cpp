// Gas-phase cost (issues 4 and 10): the flat bed of docs/model.md §11 with no particles
// (0.154 x 0.014 x 1.0 m, 14 mm slot at u_sp = 40 m/s, distributor at 2 m/s), grid 30 x 3 x 200
// refined r times in each direction. Each benchmark first runs 300 steps at CFL 0.5 (with
// multigrid) so that the jet is developing, then measures steps with the chosen preconditioner.
//   BM_FlatBedGas/r/pc/t : CG preconditioned with pc = 0 Jacobi, 1 incomplete Cholesky,
//   2 one aggregation-multigrid V-cycle with the lexicographic Gauss-Seidel smoother,
//   3 the same with the multicolour smoother (gas::Smoother, the default), on t threads
//   (GasSolver::set_threads; t = 2 only with multigrid). Times are wall times (UseRealTime).
// Counters: cell_updates/s, pressure_ms per step (wall, preconditioner set-up and solve),
// other_ms (the rest of the step: predictor, assembly, corrections, diagnostics), iterations per
// pressure solve. The warmed-up state (300 steps, one thread) is computed once per r and shared.
// Measured (shared 2-core dev box, Release, one core, tolerance 1e-8), ms per step / pressure ms /
// iterations:  18 000 cells: multigrid 9.7 / 5.8 / 7, IC 74 / 69 / 164, Jacobi 43 / 38 / 449;
//             144 000 cells: multigrid 96 / 61 / 6.5, IC 1345 / 1300 / 329, Jacobi 1018 / 977 /
//             922.
// Threads (issue 10; the same box idle, other processes < 0.02 cores during the run; min of 3
// repetitions, ms per step / pressure ms), Gauss-Seidel 1 -> 2 threads, multicolour 1 -> 2:
//    18 000 cells:  9.5 / 5.9 -> 7.6 / 5.5;   6.9 / 3.4 -> 4.4 / 2.3
//   144 000 cells: 85 / 56 -> 69 / 53;         71 / 40 -> 34 / 19
// With a second process on the other core two threads are far slower than one (every fork waits
// for a descheduled thread under libgomp's default spinning; OMP_WAIT_POLICY=passive limits it).
#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "spoutdem/gas/gas_solver.hpp"
#include "spoutdem/geometry/vessel.hpp"
#include "spoutdem/sim/assemble.hpp"

namespace {

using namespace spoutdem;

void BM_FlatBedGas(benchmark::State& state) {
  const int r = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(2));
  const gas::Preconditioner pc = state.range(1) == 0   ? gas::Preconditioner::jacobi
                                 : state.range(1) == 1 ? gas::Preconditioner::incomplete_cholesky
                                                       : gas::Preconditioner::multigrid;
  const gas::Smoother smoother =
      state.range(1) == 3 ? gas::Smoother::multicolour : gas::Smoother::gauss_seidel;
  config::VesselConfig vc{
      .width_m = 0.154,
      .depth_m = 0.014,
      .height_m = 1.0,
      .spout = config::SpoutConfig{.width_m = 0.014, .depth_m = 0.014, .center_x_m = 0.077}};
  const grid::StaggeredGrid g(sim::assemble::vessel(vc),
                              std::array<int, 3>{30 * r, 3 * r, 200 * r});
  const auto params = [&](gas::Preconditioner which, gas::Smoother sm) {
    // The manifest's defaults (sim/assemble.hpp), edited.
    gas::GasParams gp =
        sim::assemble::gas_params(config::GasConfig{}, config::JobConfig{}.gravity_m_s2);
    gp.background_velocity_m_s = 2.0;
    gp.spout_velocity_m_s = 40.0;
    gp.pressure_tolerance = 1e-8;
    gp.pressure_max_iterations = 20000;  // Jacobi needs ~900 at r = 2
    gp.preconditioner = which;
    gp.smoother = sm;
    return gp;
  };
  const grid::Field eps = g.make_cell_field(1.0);
  const grid::FaceFields beta = g.make_face_fields(0.0), vp = g.make_face_fields(0.0);
  const gas::GasStepInput in{.eps_old = eps, .eps_new = eps, .beta = beta, .particle_velocity = vp};
  const double dt = std::min(1e-4, 0.5 * g.h(2) / 40.0);
  // Warm up with multigrid (once per grid), then hand the state (u, p, t) to the solver under test.
  static std::map<int, std::unique_ptr<gas::GasSolver>> warmed;
  auto& slot = warmed[r];
  if (!slot) {
    slot = std::make_unique<gas::GasSolver>(
        g, params(gas::Preconditioner::multigrid, gas::Smoother::gauss_seidel));
    for (int s = 0; s < 300; ++s) slot->step(dt, in);
  }
  const gas::GasSolver& warm = *slot;
  gas::GasSolver solver(g, params(pc, smoother));
  solver.set_threads(threads);
  for (int d = 0; d < 3; ++d) solver.velocity(d) = warm.velocity(d);
  solver.pressure() = warm.pressure();
  solver.set_time(warm.time());
  double p_seconds = 0.0, seconds = 0.0, iterations = 0.0, steps = 0.0;
  for (auto _ : state) {
    const gas::GasStepStats st = solver.step(dt, in);
    p_seconds += st.pressure.seconds;
    seconds += st.seconds;
    iterations += st.pressure.iterations;
    steps += 1.0;
  }
  state.counters["cells"] = g.cell_count();
  state.counters["cell_updates/s"] =
      benchmark::Counter(steps * g.cell_count(), benchmark::Counter::kIsRate);
  state.counters["pressure_ms"] = 1e3 * p_seconds / steps;
  state.counters["other_ms"] = 1e3 * (seconds - p_seconds) / steps;
  state.counters["threads"] = threads;
  state.counters["iterations"] = iterations / steps;
}
BENCHMARK(BM_FlatBedGas)
    ->ArgsProduct({{1, 2}, {0, 1, 2}, {1}})
    ->ArgsProduct({{1, 2}, {3}, {1}})
    ->ArgsProduct({{1, 2}, {2, 3}, {2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

}  // namespace

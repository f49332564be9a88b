// The pressure-correction equation of the gas step: a symmetric positive definite system
//   sum_links K_l (x_a - x_b) + D_c x_c = rhs_c
// over the cells (K_l = eps_f rho eps_f / (a h^2) per face, D_c the outlet's Dirichlet part and
// the ideal gas's compressibility), solved with
// preconditioned conjugate gradient: Eigen's, with a diagonal or incomplete-Cholesky
// preconditioner, or our own with one V-cycle of cell-centred aggregation multigrid (2 per axis,
// coefficients summed over each coarse face and divided by the coarsening ratio, two forward
// Gauss-Seidel sweeps before and two backward after, so that the preconditioner is symmetric
// (lexicographic or multicolour: Smoother); dense Cholesky on the coarsest level of <= 100
// cells). The multigrid CG runs on set_threads() threads. The pattern is assembled once;
// the values change every step. Without any Dirichlet part the system is singular: the solver
// removes the mean of the right-hand side (and pins cell 0 with the Eigen preconditioners).
// Units follow the caller (x in Pa).
#pragma once

#include <array>
#include <memory>
#include <span>
#include <utility>
#include <vector>

namespace spoutdem::gas {

/// multigrid is the one the gas solver runs (GasParams::preconditioner; no manifest key chooses
/// another). jacobi and incomplete_cholesky (Eigen's) are reference implementations: only the
/// benchmarks (bench_gas, both) and the tests (incomplete_cholesky, tests/gas/test_gas.cpp) use
/// them.
enum class Preconditioner { jacobi, incomplete_cholesky, multigrid };

/// The multigrid's smoother. gauss_seidel: lexicographic (cell order forward, reversed backward),
/// serial: each cell reads the values its predecessors have just written. multicolour: the cells
/// in colour classes that no link joins (red-black on a Cartesian grid; a third colour where an
/// odd periodic axis closes a cycle), one class after another (reversed backward), the cells of a
/// class relaxed independently, so split across threads with the same bits for any count.
/// Measured (flat bed, 30 x 3 x 200 and 2x refined, jet and packed bed with a spout channel): the
/// same CG iterations in 3-D (7 and 8-9), 0.4-1 more in 2-D (30 x 1 x 200: 6 -> 7), and ~1.5-2.5x
/// faster per V-cycle on one thread (no chain of dependent divisions). The gas solver uses
/// multicolour (GasParams::smoother); results differ from gauss_seidel's within the solver
/// tolerance (~1e-7 relative after 30 steps of the flat-bed jet).
enum class Smoother { gauss_seidel, multicolour };

struct PressureSolveStats {
  int iterations = 0;
  double relative_residual = 0.0;  ///< |A x - b| / |b| at exit
  double seconds = 0.0;            ///< wall time of preconditioner set-up and solve
  bool converged = true;
};

class PressureSolver {
 public:
  /// Cells numbered i + nx (j + ny k) on a dims grid; links: the cell pairs (a, b) coupled by a
  /// face normal to link_axis; singular: no Dirichlet part exists.
  PressureSolver(std::array<int, 3> dims, std::vector<std::pair<int, int>> links,
                 const std::vector<int>& link_axis, bool singular, Preconditioner preconditioner,
                 double tolerance, int max_iterations, Smoother smoother = Smoother::gauss_seidel);
  ~PressureSolver();
  PressureSolver(PressureSolver&&) noexcept;
  PressureSolver& operator=(PressureSolver&&) noexcept;

  /// Threads of the multigrid-preconditioned CG (numerics.threads; 1 by default): its vector
  /// operations, products and dot products (per-thread partial sums added in thread order, so the
  /// same count gives the same bits), the V-cycle's residuals, restrictions, prolongations and the
  /// multicolour smoother. Serial: the lexicographic Gauss-Seidel smoother, the coarsest level's
  /// dense solve, levels under ~2000 cells, and the Jacobi and incomplete-Cholesky
  /// preconditioners (Eigen's, kept serial: EIGEN_DONT_PARALLELIZE).
  void set_threads(int threads);

  /// Solves for x (its content is the initial guess) with link coefficients K (one per link),
  /// diagonal additions D (one per cell) and right-hand side rhs (may be modified if singular).
  PressureSolveStats solve(std::span<const double> link_coeff, std::span<const double> diag,
                           std::span<double> rhs, std::span<double> x);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace spoutdem::gas

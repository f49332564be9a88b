// The only translation unit with Eigen's sparse module (it is heavy to compile).
#include "spoutdem/gas/pressure_solver.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <chrono>
#include <cmath>

#include "spoutdem/core/error.hpp"

namespace spoutdem::gas {

using SpMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

struct PressureSolver::Impl {
  int n = 0;
  std::vector<std::pair<int, int>> links;
  bool singular = false;
  Preconditioner preconditioner = Preconditioner::jacobi;
  double tolerance = 1e-8;
  int max_iterations = 500;
  SpMat a;
  std::vector<int> diag_pos;                  // value index of (c, c)
  std::vector<std::pair<int, int>> link_pos;  // value indices of (a, b) and (b, a)
  Eigen::ConjugateGradient<SpMat, Eigen::Lower | Eigen::Upper,
                           Eigen::DiagonalPreconditioner<double>>
      cg_jacobi;
  Eigen::ConjugateGradient<
      SpMat, Eigen::Lower | Eigen::Upper,
      Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::NaturalOrdering<int>>>
      cg_ic;
  bool analysed = false;

  int position(int row, int col) const {
    // Column-major: the entries of column col, rows sorted.
    const int* outer = a.outerIndexPtr();
    const int* inner = a.innerIndexPtr();
    for (int p = outer[col]; p < outer[col + 1]; ++p)
      if (inner[p] == row) return p;
    SPOUTDEM_ASSERT(false, "pressure matrix entry missing from the pattern");
    return -1;
  }
};

PressureSolver::PressureSolver(int cells, std::vector<std::pair<int, int>> links, bool singular,
                               Preconditioner preconditioner, double tolerance, int max_iterations)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.n = cells;
  m.links = std::move(links);
  m.singular = singular;
  m.preconditioner = preconditioner;
  m.tolerance = tolerance;
  m.max_iterations = max_iterations;
  std::vector<Eigen::Triplet<double, int>> t;
  t.reserve(static_cast<std::size_t>(cells) + 2 * m.links.size());
  for (int c = 0; c < cells; ++c) t.emplace_back(c, c, 1.0);
  for (auto [p, q] : m.links) {
    t.emplace_back(p, q, 1.0);
    t.emplace_back(q, p, 1.0);
  }
  m.a.resize(cells, cells);
  m.a.setFromTriplets(t.begin(), t.end());
  m.a.makeCompressed();
  m.diag_pos.resize(static_cast<std::size_t>(cells));
  for (int c = 0; c < cells; ++c) m.diag_pos[static_cast<std::size_t>(c)] = m.position(c, c);
  m.link_pos.reserve(m.links.size());
  for (auto [p, q] : m.links) m.link_pos.emplace_back(m.position(p, q), m.position(q, p));
  m.cg_jacobi.setTolerance(tolerance);
  m.cg_jacobi.setMaxIterations(max_iterations);
  m.cg_ic.setTolerance(tolerance);
  m.cg_ic.setMaxIterations(max_iterations);
}

PressureSolver::~PressureSolver() = default;
PressureSolver::PressureSolver(PressureSolver&&) noexcept = default;
PressureSolver& PressureSolver::operator=(PressureSolver&&) noexcept = default;

PressureSolveStats PressureSolver::solve(std::span<const double> link_coeff,
                                         std::span<const double> diag, std::span<double> rhs,
                                         std::span<double> x) {
  Impl& m = *impl_;
  SPOUTDEM_ASSERT(link_coeff.size() == m.links.size(), "one coefficient per link");
  SPOUTDEM_ASSERT(diag.size() == static_cast<std::size_t>(m.n) && rhs.size() == diag.size() &&
                      x.size() == diag.size(),
                  "one value per cell");
  const auto t0 = std::chrono::steady_clock::now();
  double* v = m.a.valuePtr();
  std::fill(v, v + m.a.nonZeros(), 0.0);
  for (int c = 0; c < m.n; ++c)
    v[m.diag_pos[static_cast<std::size_t>(c)]] = diag[static_cast<std::size_t>(c)];
  for (std::size_t l = 0; l < m.links.size(); ++l) {
    const double k = link_coeff[l];
    const auto [p, q] = m.links[l];
    v[m.diag_pos[static_cast<std::size_t>(p)]] += k;
    v[m.diag_pos[static_cast<std::size_t>(q)]] += k;
    v[m.link_pos[l].first] -= k;
    v[m.link_pos[l].second] -= k;
  }
  Eigen::Map<Eigen::VectorXd> b(rhs.data(), m.n);
  Eigen::Map<Eigen::VectorXd> xv(x.data(), m.n);
  if (m.singular) {
    // Pure Neumann: the system is consistent once the mean of b is removed; pin x_0 = 0 by
    // clearing row and column 0 (its equation follows from the others).
    b.array() -= b.mean();
    const double d0 = v[m.diag_pos[0]];
    const int* outer = m.a.outerIndexPtr();
    const int* inner = m.a.innerIndexPtr();
    for (int p = outer[0]; p < outer[1]; ++p) v[p] = 0.0;  // column 0
    for (int col = 0; col < m.n; ++col)
      for (int p = outer[col]; p < outer[col + 1]; ++p)
        if (inner[p] == 0) v[p] = 0.0;  // row 0
    v[m.diag_pos[0]] = d0 > 0.0 ? d0 : 1.0;
    b[0] = 0.0;
    xv[0] = 0.0;
  }
  PressureSolveStats s;
  const double bnorm = b.norm();
  if (bnorm == 0.0) {
    xv.setZero();
  } else if (m.preconditioner == Preconditioner::jacobi) {
    m.cg_jacobi.compute(m.a);
    const Eigen::VectorXd guess = xv;
    xv = m.cg_jacobi.solveWithGuess(b, guess);
    s.iterations = static_cast<int>(m.cg_jacobi.iterations());
    s.converged = m.cg_jacobi.info() == Eigen::Success;
  } else {
    if (!m.analysed) {
      m.cg_ic.analyzePattern(m.a);
      m.analysed = true;
    }
    m.cg_ic.factorize(m.a);
    const Eigen::VectorXd guess = xv;
    xv = m.cg_ic.solveWithGuess(b, guess);
    s.iterations = static_cast<int>(m.cg_ic.iterations());
    s.converged = m.cg_ic.info() == Eigen::Success;
  }
  s.relative_residual = bnorm == 0.0 ? 0.0 : (m.a * xv - b).norm() / bnorm;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace spoutdem::gas

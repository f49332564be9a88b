// The only translation unit with Eigen's sparse module (it is heavy to compile).
#include "spoutdem/gas/pressure_solver.hpp"

#include <Eigen/Dense>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <chrono>
#include <cmath>
#include <map>
#include <tuple>

#include "spoutdem/core/error.hpp"

namespace spoutdem::gas {

using SpMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

namespace {

/// One level of the aggregation hierarchy: the link form of the operator and its CSR rows.
struct Level {
  std::array<int, 3> dims{};
  int n = 0;
  std::vector<std::pair<int, int>> links;
  std::vector<int> axis;
  std::vector<double> k, d;  // link coefficients, Dirichlet diagonal
  std::vector<int> row_ptr, col, link_pos_ab, link_pos_ba;
  std::vector<double> val, diag;            // off-diagonal values, full diagonal
  std::vector<int> agg;                     // cell -> cell of the next level
  std::vector<int> link_to_coarse;          // link -> link of the next level, or -1
  std::array<double, 3> ratio = {1, 1, 1};  // coarsening ratio to the next level per axis
  std::vector<double> x, b, r;

  void build_rows() {
    std::vector<int> count(static_cast<std::size_t>(n) + 1, 0);
    for (auto [p, q] : links) {
      ++count[static_cast<std::size_t>(p) + 1];
      ++count[static_cast<std::size_t>(q) + 1];
    }
    row_ptr.assign(static_cast<std::size_t>(n) + 1, 0);
    for (int i = 0; i < n; ++i)
      row_ptr[i + 1] = row_ptr[i] + count[static_cast<std::size_t>(i) + 1];
    col.assign(static_cast<std::size_t>(row_ptr[n]), 0);
    val.assign(col.size(), 0.0);
    std::vector<int> fill(row_ptr.begin(), row_ptr.end() - 1);
    link_pos_ab.resize(links.size());
    link_pos_ba.resize(links.size());
    for (std::size_t l = 0; l < links.size(); ++l) {
      const auto [p, q] = links[l];
      link_pos_ab[l] = fill[static_cast<std::size_t>(p)]++;
      col[static_cast<std::size_t>(link_pos_ab[l])] = q;
      link_pos_ba[l] = fill[static_cast<std::size_t>(q)]++;
      col[static_cast<std::size_t>(link_pos_ba[l])] = p;
    }
    diag.assign(static_cast<std::size_t>(n), 0.0);
    k.assign(links.size(), 0.0);
    d.assign(static_cast<std::size_t>(n), 0.0);
    x.assign(static_cast<std::size_t>(n), 0.0);
    b = r = x;
  }
  void set_values() {
    for (int c = 0; c < n; ++c) diag[static_cast<std::size_t>(c)] = d[static_cast<std::size_t>(c)];
    for (std::size_t l = 0; l < links.size(); ++l) {
      const auto [p, q] = links[l];
      diag[static_cast<std::size_t>(p)] += k[l];
      diag[static_cast<std::size_t>(q)] += k[l];
      val[static_cast<std::size_t>(link_pos_ab[l])] = -k[l];
      val[static_cast<std::size_t>(link_pos_ba[l])] = -k[l];
    }
  }
  double row_dot(int i, const std::vector<double>& v) const {
    double s = 0.0;
    for (int p = row_ptr[i]; p < row_ptr[i + 1]; ++p)
      s += val[static_cast<std::size_t>(p)] *
           v[static_cast<std::size_t>(col[static_cast<std::size_t>(p)])];
    return s;
  }
  void gauss_seidel(bool forward) {
    if (forward) {
      for (int i = 0; i < n; ++i)
        x[static_cast<std::size_t>(i)] =
            (b[static_cast<std::size_t>(i)] - row_dot(i, x)) / diag[static_cast<std::size_t>(i)];
    } else {
      for (int i = n - 1; i >= 0; --i)
        x[static_cast<std::size_t>(i)] =
            (b[static_cast<std::size_t>(i)] - row_dot(i, x)) / diag[static_cast<std::size_t>(i)];
    }
  }
};

}  // namespace

/// Aggregation multigrid over the cell grid, applied as one symmetric V-cycle (a fixed SPD
/// preconditioner for CG: forward Gauss-Seidel before, backward after the coarse correction).
class Multigrid {
 public:
  Multigrid(std::array<int, 3> dims, std::vector<std::pair<int, int>> links,
            const std::vector<int>& axis, bool singular)
      : singular_(singular) {
    Level l0;
    l0.dims = dims;
    l0.n = dims[0] * dims[1] * dims[2];
    l0.links = std::move(links);
    l0.axis = axis;
    l0.build_rows();
    levels_.push_back(std::move(l0));
    while (levels_.back().n > kCoarsest) coarsen();
    const int nc = levels_.back().n;
    coarse_.resize(nc, nc);
  }

  /// Sets the fine coefficients and restricts them down the hierarchy.
  void set(std::span<const double> k, std::span<const double> d) {
    Level& f = levels_[0];
    std::copy(k.begin(), k.end(), f.k.begin());
    std::copy(d.begin(), d.end(), f.d.begin());
    for (std::size_t l = 0; l + 1 < levels_.size(); ++l) {
      Level& a = levels_[l];
      Level& c = levels_[l + 1];
      std::fill(c.k.begin(), c.k.end(), 0.0);
      std::fill(c.d.begin(), c.d.end(), 0.0);
      for (std::size_t i = 0; i < a.links.size(); ++i) {
        const int cl = a.link_to_coarse[i];
        if (cl >= 0)
          c.k[static_cast<std::size_t>(cl)] +=
              a.k[i] / a.ratio[static_cast<std::size_t>(a.axis[i])];
      }
      for (int i = 0; i < a.n; ++i)
        c.d[static_cast<std::size_t>(a.agg[static_cast<std::size_t>(i)])] +=
            a.d[static_cast<std::size_t>(i)] / a.ratio[2];
    }
    for (Level& l : levels_) l.set_values();
    const Level& c = levels_.back();
    coarse_.setZero();
    for (int i = 0; i < c.n; ++i) {
      coarse_(i, i) = c.diag[static_cast<std::size_t>(i)];
      for (int p = c.row_ptr[i]; p < c.row_ptr[i + 1]; ++p)
        coarse_(i, c.col[static_cast<std::size_t>(p)]) += c.val[static_cast<std::size_t>(p)];
    }
    if (singular_) {
      // Pure Neumann: A_c + alpha 1 1^T is SPD and, for a right-hand side of zero sum (which
      // restricted residuals have), gives the solution of zero sum of the singular system.
      coarse_.array() += coarse_.diagonal().mean() / c.n;
    }
    llt_.compute(coarse_);
  }

  /// z = M^-1 r (one V-cycle from zero).
  void apply(const double* r, double* z) {
    Level& f = levels_[0];
    std::copy(r, r + f.n, f.b.begin());
    cycle(0);
    std::copy(f.x.begin(), f.x.end(), z);
  }

  /// y = A x on the fine level.
  void multiply(const double* x, double* y) const {
    const Level& f = levels_[0];
    for (int i = 0; i < f.n; ++i) {
      double s = f.diag[static_cast<std::size_t>(i)] * x[i];
      for (int p = f.row_ptr[i]; p < f.row_ptr[i + 1]; ++p)
        s += f.val[static_cast<std::size_t>(p)] * x[f.col[static_cast<std::size_t>(p)]];
      y[i] = s;
    }
  }
  int levels() const { return static_cast<int>(levels_.size()); }

 private:
  static constexpr int kCoarsest = 100;
  // Gauss-Seidel sweeps before and after the coarse correction. On the flat bed (30 x 3 x 200)
  // 1, 2, 3 sweeps take 12, 7, 5 CG iterations at about the same cost; 2 is the middle.
  static constexpr int kSweeps = 2;

  void coarsen() {
    const Level& f = levels_.back();
    Level c;
    Level& fm = levels_.back();
    for (int a = 0; a < 3; ++a) {
      const int r = f.dims[a] >= 2 ? 2 : 1;
      fm.ratio[static_cast<std::size_t>(a)] = r;
      c.dims[a] = f.dims[a] / r;
    }
    c.n = c.dims[0] * c.dims[1] * c.dims[2];
    fm.agg.resize(static_cast<std::size_t>(f.n));
    for (int k = 0; k < f.dims[2]; ++k)
      for (int j = 0; j < f.dims[1]; ++j)
        for (int i = 0; i < f.dims[0]; ++i) {
          const int ci = std::min(i / static_cast<int>(f.ratio[0]), c.dims[0] - 1);
          const int cj = std::min(j / static_cast<int>(f.ratio[1]), c.dims[1] - 1);
          const int ck = std::min(k / static_cast<int>(f.ratio[2]), c.dims[2] - 1);
          fm.agg[static_cast<std::size_t>(i + f.dims[0] * (j + f.dims[1] * k))] =
              ci + c.dims[0] * (cj + c.dims[1] * ck);
        }
    std::map<std::tuple<int, int, int>, int> index;
    fm.link_to_coarse.assign(f.links.size(), -1);
    for (std::size_t l = 0; l < f.links.size(); ++l) {
      int p = fm.agg[static_cast<std::size_t>(f.links[l].first)];
      int q = fm.agg[static_cast<std::size_t>(f.links[l].second)];
      if (p == q) continue;
      if (p > q) std::swap(p, q);
      const auto key = std::make_tuple(p, q, f.axis[l]);
      auto it = index.find(key);
      if (it == index.end()) {
        it = index.emplace(key, static_cast<int>(c.links.size())).first;
        c.links.emplace_back(p, q);
        c.axis.push_back(f.axis[l]);
      }
      fm.link_to_coarse[l] = it->second;
    }
    c.build_rows();
    levels_.push_back(std::move(c));
  }

  void cycle(std::size_t l) {
    Level& a = levels_[l];
    if (l + 1 == levels_.size()) {
      Eigen::Map<const Eigen::VectorXd> b(a.b.data(), a.n);
      Eigen::Map<Eigen::VectorXd>(a.x.data(), a.n) = llt_.solve(b);
      return;
    }
    std::fill(a.x.begin(), a.x.end(), 0.0);
    for (int q = 0; q < kSweeps; ++q) a.gauss_seidel(true);
    for (int i = 0; i < a.n; ++i)
      a.r[static_cast<std::size_t>(i)] =
          a.b[static_cast<std::size_t>(i)] -
          a.diag[static_cast<std::size_t>(i)] * a.x[static_cast<std::size_t>(i)] -
          a.row_dot(i, a.x);
    Level& c = levels_[l + 1];
    std::fill(c.b.begin(), c.b.end(), 0.0);
    for (int i = 0; i < a.n; ++i)
      c.b[static_cast<std::size_t>(a.agg[static_cast<std::size_t>(i)])] +=
          a.r[static_cast<std::size_t>(i)];
    cycle(l + 1);
    for (int i = 0; i < a.n; ++i)
      a.x[static_cast<std::size_t>(i)] +=
          c.x[static_cast<std::size_t>(a.agg[static_cast<std::size_t>(i)])];
    for (int q = 0; q < kSweeps; ++q) a.gauss_seidel(false);
  }

  bool singular_ = false;
  std::vector<Level> levels_;
  Eigen::MatrixXd coarse_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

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
  std::unique_ptr<Multigrid> mg;
  Eigen::VectorXd r, z, dir, ap;

  PressureSolveStats pcg_multigrid(std::span<const double> k, std::span<const double> d,
                                   const Eigen::Map<Eigen::VectorXd>& b,
                                   Eigen::Map<Eigen::VectorXd>& x) {
    mg->set(k, d);
    r.resize(n);
    z.resize(n);
    dir.resize(n);
    ap.resize(n);
    mg->multiply(x.data(), ap.data());
    r = b - ap;
    const double target = tolerance * b.norm();
    PressureSolveStats s;
    s.converged = false;
    if (r.norm() <= target) {
      s.converged = true;
      return s;
    }
    mg->apply(r.data(), z.data());
    dir = z;
    double rz = r.dot(z);
    for (int it = 1; it <= max_iterations; ++it) {
      mg->multiply(dir.data(), ap.data());
      const double alpha = rz / dir.dot(ap);
      x += alpha * dir;
      r -= alpha * ap;
      s.iterations = it;
      if (r.norm() <= target) {
        s.converged = true;
        break;
      }
      mg->apply(r.data(), z.data());
      const double rz_new = r.dot(z);
      dir = z + (rz_new / rz) * dir;
      rz = rz_new;
    }
    return s;
  }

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

PressureSolver::PressureSolver(std::array<int, 3> dims, std::vector<std::pair<int, int>> links,
                               std::vector<int> link_axis, bool singular,
                               Preconditioner preconditioner, double tolerance, int max_iterations)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  const int cells = dims[0] * dims[1] * dims[2];
  m.n = cells;
  if (preconditioner == Preconditioner::multigrid) {
    m.mg = std::make_unique<Multigrid>(dims, links, link_axis, singular);
  }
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
  if (m.mg) {
    // Multigrid keeps its own copy of the operator; its CG residual is the true residual
    // (recomputed below from the fine operator).
    Eigen::Map<Eigen::VectorXd> b(rhs.data(), m.n);
    Eigen::Map<Eigen::VectorXd> xv(x.data(), m.n);
    if (m.singular) b.array() -= b.mean();  // CG stays in the range once b has zero sum
    const double bnorm = b.norm();
    PressureSolveStats s;
    if (bnorm == 0.0) {
      xv.setZero();
    } else {
      s = m.pcg_multigrid(link_coeff, diag, b, xv);
      m.mg->multiply(xv.data(), m.ap.data());
      s.relative_residual = (b - m.ap).norm() / bnorm;
    }
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return s;
  }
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

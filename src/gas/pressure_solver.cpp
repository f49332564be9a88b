// The only translation unit with Eigen's sparse module (it is heavy to compile).
#include "spoutdem/gas/pressure_solver.hpp"

#include <Eigen/Dense>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <chrono>
#include <cmath>
#include <map>
#include <tuple>

#include "parallel_loops.hpp"
#include "spoutdem/core/error.hpp"

namespace spoutdem::gas {

using SpMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

namespace {

using detail::for_ranges;
using detail::sum_ranges;

using Seg = Eigen::Map<Eigen::VectorXd>;
using ConstSeg = Eigen::Map<const Eigen::VectorXd>;
Seg seg(double* v, parallel::Range r) {
  return Seg(v + r.begin, static_cast<Eigen::Index>(r.end - r.begin));
}
ConstSeg seg(const double* v, parallel::Range r) {
  return ConstSeg(v + r.begin, static_cast<Eigen::Index>(r.end - r.begin));
}

/// One level of the aggregation hierarchy: the link form of the operator and its CSR rows.
struct Level {
  std::array<int, 3> dims{};
  int n = 0;
  std::vector<std::pair<int, int>> links;
  std::vector<int> axis;
  std::vector<double> k, d;  // link coefficients, Dirichlet diagonal
  std::vector<int> row_ptr, col, link_pos_ab, link_pos_ba;
  std::vector<int> entry_link;              // CSR entry -> its link
  std::vector<double> val, diag;            // off-diagonal values, full diagonal
  std::vector<int> agg;                     // cell -> cell of the next level
  std::vector<int> link_to_coarse;          // link -> link of the next level, or -1
  std::array<double, 3> ratio = {1, 1, 1};  // coarsening ratio to the next level per axis
  // The inverses of agg and link_to_coarse (coarse cell or link -> its fine ones, ascending), so
  // that restrictions are gathers in the order of the serial scatters.
  std::vector<int> child_ptr, child, fine_link_ptr, fine_link;
  // Cells grouped by colour (no link joins two cells of a colour; greedy in cell order, so a
  // Cartesian grid is red-black), ascending within a colour: the multicolour smoother.
  std::vector<int> colour_ptr, colour_cell;
  std::vector<double> x, b, r;  // solution, right-hand side, residual (level 0: the CG's z, r)

  std::size_t cells() const { return static_cast<std::size_t>(n); }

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
    entry_link.assign(col.size(), 0);
    val.assign(col.size(), 0.0);
    std::vector<int> fill(row_ptr.begin(), row_ptr.end() - 1);
    link_pos_ab.resize(links.size());
    link_pos_ba.resize(links.size());
    for (std::size_t l = 0; l < links.size(); ++l) {
      const auto [p, q] = links[l];
      link_pos_ab[l] = fill[static_cast<std::size_t>(p)]++;
      col[static_cast<std::size_t>(link_pos_ab[l])] = q;
      entry_link[static_cast<std::size_t>(link_pos_ab[l])] = static_cast<int>(l);
      link_pos_ba[l] = fill[static_cast<std::size_t>(q)]++;
      col[static_cast<std::size_t>(link_pos_ba[l])] = p;
      entry_link[static_cast<std::size_t>(link_pos_ba[l])] = static_cast<int>(l);
    }
    diag.assign(static_cast<std::size_t>(n), 0.0);
    k.assign(links.size(), 0.0);
    d.assign(static_cast<std::size_t>(n), 0.0);
    x.assign(static_cast<std::size_t>(n), 0.0);
    b = r = x;
    build_colours();
  }
  void build_colours() {
    std::vector<int> colour(static_cast<std::size_t>(n), -1);
    int colours = 0;
    std::vector<char> used;
    for (int i = 0; i < n; ++i) {
      used.assign(static_cast<std::size_t>(colours) + 1, 0);
      for (int p = row_ptr[i]; p < row_ptr[i + 1]; ++p) {
        const int c = colour[static_cast<std::size_t>(col[static_cast<std::size_t>(p)])];
        if (c >= 0) used[static_cast<std::size_t>(c)] = 1;
      }
      int c = 0;
      while (used[static_cast<std::size_t>(c)]) ++c;
      colour[static_cast<std::size_t>(i)] = c;
      colours = std::max(colours, c + 1);
    }
    colour_ptr.assign(static_cast<std::size_t>(colours) + 1, 0);
    for (int c : colour) ++colour_ptr[static_cast<std::size_t>(c) + 1];
    for (int c = 0; c < colours; ++c)
      colour_ptr[static_cast<std::size_t>(c) + 1] += colour_ptr[static_cast<std::size_t>(c)];
    colour_cell.resize(static_cast<std::size_t>(n));
    std::vector<int> fill(colour_ptr.begin(), colour_ptr.end() - 1);
    for (int i = 0; i < n; ++i)
      colour_cell[static_cast<std::size_t>(
          fill[static_cast<std::size_t>(colour[static_cast<std::size_t>(i)])]++)] = i;
  }
  /// The full diagonal and the off-diagonal values from k and d. Row by row: each row adds its
  /// links in link order, as a scatter over the links would.
  void set_values(int threads) {
    for_ranges(threads, cells(), cells(), [&](parallel::Range rg) {
      for (std::size_t i = rg.begin; i < rg.end; ++i) {
        double dg = d[i];
        for (int p = row_ptr[i]; p < row_ptr[i + 1]; ++p) {
          const double kl = k[static_cast<std::size_t>(entry_link[static_cast<std::size_t>(p)])];
          dg += kl;
          val[static_cast<std::size_t>(p)] = -kl;
        }
        diag[i] = dg;
      }
    });
  }
  double row_dot(std::size_t i, const double* v) const {
    double s = 0.0;
    for (int p = row_ptr[i]; p < row_ptr[i + 1]; ++p)
      s += val[static_cast<std::size_t>(p)] *
           v[static_cast<std::size_t>(col[static_cast<std::size_t>(p)])];
    return s;
  }
  void relax(std::size_t i) { x[i] = (b[i] - row_dot(i, x.data())) / diag[i]; }
  /// One lexicographic Gauss-Seidel sweep (serial: each cell reads its predecessors' new values).
  void gauss_seidel(bool forward) {
    const auto m = static_cast<std::size_t>(n);
    if (forward) {
      for (std::size_t i = 0; i < m; ++i) relax(i);
    } else {
      for (std::size_t i = m; i-- > 0;) relax(i);
    }
  }
  /// One multicolour Gauss-Seidel sweep: the colours in turn (reversed backward), the cells of a
  /// colour independent of each other, so split across threads with the same bits for any count.
  void multicolour(bool forward, int threads) {
    const int colours = static_cast<int>(colour_ptr.size()) - 1;
    for (int q = 0; q < colours; ++q) {
      const auto c = static_cast<std::size_t>(forward ? q : colours - 1 - q);
      const int* cells = colour_cell.data() + colour_ptr[c];
      const auto m = static_cast<std::size_t>(colour_ptr[c + 1] - colour_ptr[c]);
      for_ranges(threads, m, m, [&](parallel::Range rg) {
        for (std::size_t j = rg.begin; j < rg.end; ++j) relax(static_cast<std::size_t>(cells[j]));
      });
    }
  }
  /// r = b - A x.
  void residual(int threads) {
    for_ranges(threads, cells(), cells(), [&](parallel::Range rg) {
      for (std::size_t i = rg.begin; i < rg.end; ++i)
        r[i] = b[i] - diag[i] * x[i] - row_dot(i, x.data());
    });
  }
};

/// Inverse of a many-to-one map `to` (entries -1 skipped) onto [0, m): ptr/list, ascending.
void invert(const std::vector<int>& to, int m, std::vector<int>& ptr, std::vector<int>& list) {
  ptr.assign(static_cast<std::size_t>(m) + 1, 0);
  for (int t : to)
    if (t >= 0) ++ptr[static_cast<std::size_t>(t) + 1];
  for (int c = 0; c < m; ++c)
    ptr[static_cast<std::size_t>(c) + 1] += ptr[static_cast<std::size_t>(c)];
  list.resize(static_cast<std::size_t>(ptr[static_cast<std::size_t>(m)]));
  std::vector<int> fill(ptr.begin(), ptr.end() - 1);
  for (std::size_t i = 0; i < to.size(); ++i)
    if (to[i] >= 0)
      list[static_cast<std::size_t>(fill[static_cast<std::size_t>(to[i])]++)] = static_cast<int>(i);
}

}  // namespace

/// Aggregation multigrid over the cell grid, applied as one symmetric V-cycle (a fixed SPD
/// preconditioner for CG: forward Gauss-Seidel before, backward after the coarse correction;
/// lexicographic or multicolour). On threads: every level's element-wise loops, residuals,
/// restrictions (gathers), prolongations and, multicolour, the smoothing; serial: the
/// lexicographic smoother, the coarsest level's dense solve, and levels under kMinParallelWork
/// cells (where a fork costs more than the loop).
class Multigrid {
 public:
  Multigrid(std::array<int, 3> dims, std::vector<std::pair<int, int>> links,
            const std::vector<int>& axis, bool singular, Smoother smoother)
      : singular_(singular), multicolour_(smoother == Smoother::multicolour) {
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

  void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }

  /// Sets the fine coefficients and restricts them down the hierarchy.
  void set(std::span<const double> k, std::span<const double> d) {
    Level& f = levels_[0];
    std::copy(k.begin(), k.end(), f.k.begin());
    std::copy(d.begin(), d.end(), f.d.begin());
    for (std::size_t l = 0; l + 1 < levels_.size(); ++l) {
      const Level& a = levels_[l];
      Level& c = levels_[l + 1];
      // Gathers over the fine links and cells of each coarse one, ascending: the sums of the
      // scatter c.k[to_coarse[i]] += ... over i, in the same order.
      for_ranges(threads_, c.links.size(), c.links.size(), [&](parallel::Range rg) {
        for (std::size_t cl = rg.begin; cl < rg.end; ++cl) {
          double s = 0.0;
          for (int q = a.fine_link_ptr[cl]; q < a.fine_link_ptr[cl + 1]; ++q) {
            const auto i = static_cast<std::size_t>(a.fine_link[static_cast<std::size_t>(q)]);
            s += a.k[i] / a.ratio[static_cast<std::size_t>(a.axis[i])];
          }
          c.k[cl] = s;
        }
      });
      for_ranges(threads_, c.cells(), c.cells(), [&](parallel::Range rg) {
        for (std::size_t cc = rg.begin; cc < rg.end; ++cc) {
          double s = 0.0;
          for (int q = a.child_ptr[cc]; q < a.child_ptr[cc + 1]; ++q)
            s += a.d[static_cast<std::size_t>(a.child[static_cast<std::size_t>(q)])] / a.ratio[2];
          c.d[cc] = s;
        }
      });
    }
    for (Level& l : levels_) l.set_values(threads_);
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

  /// The fine level's right-hand side r and solution z of apply() (one value per cell), which
  /// the CG uses as its residual and preconditioned residual vectors.
  double* fine_rhs() { return levels_[0].b.data(); }
  double* fine_solution() { return levels_[0].x.data(); }
  /// z = M^-1 r (one V-cycle from zero) with r in fine_rhs(), z in fine_solution().
  void apply() { cycle(0); }

  /// y = A x on the fine level, for the rows of rg.
  void multiply(const double* x, double* y, parallel::Range rg) const {
    const Level& f = levels_[0];
    for (std::size_t i = rg.begin; i < rg.end; ++i) {
      double s = f.diag[i] * x[i];
      for (int p = f.row_ptr[i]; p < f.row_ptr[i + 1]; ++p)
        s += f.val[static_cast<std::size_t>(p)] * x[f.col[static_cast<std::size_t>(p)]];
      y[i] = s;
    }
  }
  /// y = A x on the fine level.
  void multiply(const double* x, double* y) const {
    for_ranges(threads_, levels_[0].cells(), levels_[0].cells(),
               [&](parallel::Range rg) { multiply(x, y, rg); });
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
    invert(fm.agg, c.n, fm.child_ptr, fm.child);
    invert(fm.link_to_coarse, static_cast<int>(c.links.size()), fm.fine_link_ptr, fm.fine_link);
    c.build_rows();
    levels_.push_back(std::move(c));
  }

  void smooth(Level& a, bool forward) {
    for (int q = 0; q < kSweeps; ++q) {
      if (multicolour_)
        a.multicolour(forward, threads_);
      else
        a.gauss_seidel(forward);
    }
  }

  void cycle(std::size_t l) {
    Level& a = levels_[l];
    if (l + 1 == levels_.size()) {
      Eigen::Map<const Eigen::VectorXd> b(a.b.data(), a.n);
      Eigen::Map<Eigen::VectorXd>(a.x.data(), a.n) = llt_.solve(b);
      return;
    }
    for_ranges(threads_, a.cells(), a.cells(),
               [&](parallel::Range rg) { seg(a.x.data(), rg).setZero(); });
    smooth(a, true);
    a.residual(threads_);
    Level& c = levels_[l + 1];
    // Restriction: each coarse cell sums its fine cells' residuals in ascending order.
    for_ranges(threads_, c.cells(), c.cells(), [&](parallel::Range rg) {
      for (std::size_t cc = rg.begin; cc < rg.end; ++cc) {
        double s = 0.0;
        for (int q = a.child_ptr[cc]; q < a.child_ptr[cc + 1]; ++q)
          s += a.r[static_cast<std::size_t>(a.child[static_cast<std::size_t>(q)])];
        c.b[cc] = s;
      }
    });
    cycle(l + 1);
    for_ranges(threads_, a.cells(), a.cells(), [&](parallel::Range rg) {
      for (std::size_t i = rg.begin; i < rg.end; ++i)
        a.x[i] += c.x[static_cast<std::size_t>(a.agg[i])];
    });
    smooth(a, false);
  }

  bool singular_ = false;
  int threads_ = 1;
  bool multicolour_ = false;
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
  Eigen::VectorXd dir, ap;

  int threads = 1;

  /// Conjugate gradient preconditioned with one V-cycle. Every vector operation runs over the
  /// threads' fixed chunks of the cells; each dot product is the sum of the chunks' partial dots
  /// (Eigen's over the chunk) added in chunk order, so the bits depend on the thread count only,
  /// and with one thread they are those of Eigen's whole-vector expressions.
  PressureSolveStats pcg_multigrid(std::span<const double> k, std::span<const double> d,
                                   const Eigen::Map<Eigen::VectorXd>& b,
                                   Eigen::Map<Eigen::VectorXd>& x) {
    mg->set(k, d);
    dir.resize(n);
    ap.resize(n);
    const auto m = static_cast<std::size_t>(n);
    const int t = threads;
    double* xp = x.data();
    const double* bp = b.data();
    // r and z live in the V-cycle's fine level (its right-hand side and solution): no copies.
    double *rp = mg->fine_rhs(), *zp = mg->fine_solution(), *dp = dir.data(), *app = ap.data();
    mg->multiply(xp, app);
    const double r2 = sum_ranges(t, m, m, [&](parallel::Range rg) {
      seg(rp, rg) = seg(bp, rg) - seg(app, rg);
      return seg(rp, rg).squaredNorm();
    });
    const double target = tolerance * std::sqrt(sum_ranges(t, m, m, [&](parallel::Range rg) {
                            return seg(bp, rg).squaredNorm();
                          }));
    PressureSolveStats s;
    s.converged = false;
    if (std::sqrt(r2) <= target) {
      s.converged = true;
      return s;
    }
    mg->apply();
    double rz = sum_ranges(t, m, m, [&](parallel::Range rg) {
      seg(dp, rg) = seg(zp, rg);
      return seg(rp, rg).dot(seg(zp, rg));
    });
    for (int it = 1; it <= max_iterations; ++it) {
      const double dap = sum_ranges(t, m, m, [&](parallel::Range rg) {
        mg->multiply(dp, app, rg);
        return seg(dp, rg).dot(seg(app, rg));
      });
      const double alpha = rz / dap;
      const double rr = sum_ranges(t, m, m, [&](parallel::Range rg) {
        seg(xp, rg) += alpha * seg(dp, rg);
        seg(rp, rg) -= alpha * seg(app, rg);
        return seg(rp, rg).squaredNorm();
      });
      s.iterations = it;
      if (std::sqrt(rr) <= target) {
        s.converged = true;
        break;
      }
      mg->apply();
      const double rz_new =
          sum_ranges(t, m, m, [&](parallel::Range rg) { return seg(rp, rg).dot(seg(zp, rg)); });
      const double beta = rz_new / rz;
      for_ranges(t, m, m,
                 [&](parallel::Range rg) { seg(dp, rg) = seg(zp, rg) + beta * seg(dp, rg); });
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
                               const std::vector<int>& link_axis, bool singular,
                               Preconditioner preconditioner, double tolerance, int max_iterations,
                               Smoother smoother)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  const int cells = dims[0] * dims[1] * dims[2];
  m.n = cells;
  if (preconditioner == Preconditioner::multigrid) {
    m.mg = std::make_unique<Multigrid>(dims, links, link_axis, singular, smoother);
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

void PressureSolver::set_threads(int threads) {
  impl_->threads = threads < 1 ? 1 : threads;
  if (impl_->mg) impl_->mg->set_threads(impl_->threads);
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
    const auto n = static_cast<std::size_t>(m.n);
    double* bp = b.data();
    if (m.singular) {
      // CG stays in the range once b has zero sum.
      const double mean =
          sum_ranges(m.threads, n, n, [&](parallel::Range rg) { return seg(bp, rg).sum(); }) /
          static_cast<double>(m.n);
      for_ranges(m.threads, n, n, [&](parallel::Range rg) { seg(bp, rg).array() -= mean; });
    }
    const double bnorm = std::sqrt(
        sum_ranges(m.threads, n, n, [&](parallel::Range rg) { return seg(bp, rg).squaredNorm(); }));
    PressureSolveStats s;
    if (bnorm == 0.0) {
      xv.setZero();
    } else {
      s = m.pcg_multigrid(link_coeff, diag, b, xv);
      const double* ap = m.ap.data();
      const double r2 = sum_ranges(m.threads, n, n, [&](parallel::Range rg) {
        m.mg->multiply(xv.data(), m.ap.data(), rg);
        return (seg(bp, rg) - seg(ap, rg)).squaredNorm();
      });
      s.relative_residual = std::sqrt(r2) / bnorm;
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

#include "spoutdem/coupling/mapping.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "spoutdem/core/error.hpp"
#include "spoutdem/core/parallel.hpp"
#include "stencil_loops.hpp"

namespace spoutdem::coupling {
namespace {

/// One axis of a stencil under construction: count nodes with their weights.
struct AxisList {
  int& count;
  int* node;
  double* weight;
};

/// Adds weight w to node k of the axis (merging a node already listed).
void add(AxisList s, int k, double w) {
  if (!(w > 0.0)) return;
  int& n = s.count;
  for (int m = 0; m < n; ++m) {
    if (s.node[m] == k) {
      s.weight[m] += w;
      return;
    }
  }
  if (n == Stencil::kMax)
    throw RuntimeError("mapping: a particle covers more than " + std::to_string(Stencil::kMax) +
                       " grid nodes along one axis; use a finer kernel or coarser cells");
  s.node[n] = k;
  s.weight[n] = w;
  ++n;
}

/// Overlaps of the piece [p, q] ⊂ [0, L] with control intervals [k h, (k + 1) h], k = 0..m−1,
/// added to nodes k + shift (mod m if wrap).
void overlap_cells(AxisList s, double p, double q, double h, int m, int shift, bool wrap) {
  if (!(q > p)) return;
  const int k0 = std::clamp(static_cast<int>(std::floor(p / h)), 0, m - 1);
  const int k1 = std::clamp(static_cast<int>(std::floor(q / h)), 0, m - 1);
  for (int k = k0; k <= k1; ++k) {
    const double lo = k * h, hi = k == m - 1 ? m * h : (k + 1) * h;
    const double w = std::min(q, hi) - std::max(p, lo);
    int node = k + shift;
    if (wrap) node = ((node % m) + m) % m;
    add(s, node, w);
  }
}

}  // namespace

namespace detail {

void copy_periodic_duplicate(const grid::StaggeredGrid& g, int d, grid::Field& f) {
  if (!g.periodic(d) || g.collapsed(d)) return;
  const auto e = g.face_extent(d);
  std::array<int, 3> hi = e;
  hi[d] = 1;
  const std::ptrdiff_t shift = f.stride(d) * g.n(d);
  for (int k = 0; k < hi[2]; ++k)
    for (int j = 0; j < hi[1]; ++j)
      for (int i = 0; i < hi[0]; ++i) {
        const std::size_t at = f.index(i, j, k);
        f[at + static_cast<std::size_t>(shift)] = f[at];
      }
}

}  // namespace detail

Mapper::Mapper(const grid::StaggeredGrid& grid, MappingKernel kernel, double width_cells)
    : grid_(grid), kernel_(kernel), width_cells_(width_cells) {
  if (!(width_cells >= 1.0 && width_cells <= 5.0))
    // The manifest's /gas/mapping_width_cells is refused by the reader first.
    throw InputError("coupling::Mapper width_cells", std::to_string(width_cells),
                     "must be in [1, 5]");
}

double Mapper::box_side(int axis, double d_p) const {
  const double h = grid_.h(axis);
  double s = h;  // trilinear
  switch (kernel_) {
    case MappingKernel::trilinear:
      break;
    case MappingKernel::cube:
      s = std::cbrt(std::numbers::pi / 6.0) * d_p;
      break;
    case MappingKernel::smooth:
      s = width_cells_ * h;
      break;
  }
  return std::min(s, grid_.n(axis) * h);  // at most the whole axis: one fold at each wall
}

void Mapper::axis_nodes(bool normal, int axis, double x, double d_p, int& count, int* node,
                        double* weight) const {
  const AxisList st{count, node, weight};
  const int n = grid_.n(axis);
  const double h = grid_.h(axis);
  const double length = n * h;
  if (grid_.collapsed(axis)) {
    if (!normal) add(st, 0, 1.0);
    return;  // the faces normal to a collapsed axis carry no unknown
  }
  if (kernel_ == MappingKernel::trilinear) {
    // The box of side h in closed form: the tent over the two nearest nodes (positions
    // (k + ½) h for cells and tangential faces, k h for normal faces). A node beyond a wall is
    // the mirror of its neighbour inside (the fold), a wall face merges into the interior face
    // next to it, a periodic axis wraps: the same weights as the general overlap below.
    const double y = x / h - (normal ? 0.0 : 0.5);
    const double k0 = std::floor(y);
    const double f = y - k0;
    const int k = static_cast<int>(k0);
    auto place = [&](int nd, double w) {
      if (grid_.periodic(axis)) {
        nd = ((nd % n) + n) % n;
      } else if (normal) {
        nd = std::clamp(nd, 1, n - 1);
      } else {
        nd = std::clamp(nd, 0, n - 1);
      }
      add(st, nd, w);
    };
    place(k, 1.0 - f);
    place(k + 1, f);
    return;
  }
  const double side = box_side(axis, d_p);
  const double a = x - 0.5 * side, b = x + 0.5 * side;
  if (grid_.periodic(axis)) {
    // Normal faces: face k's control interval is [(k − ½) h, (k + ½) h]; shifting by h/2 makes it
    // [k h, (k + 1) h] like a cell's. Split the wrapped interval at multiples of L.
    const double off = normal ? 0.5 * h : 0.0;
    double p = a + off, q = b + off;
    const double base = length * std::floor(p / length);
    p -= base;
    q -= base;
    overlap_cells(st, p, std::min(q, length), h, n, 0, true);
    if (q > length) overlap_cells(st, 0.0, q - length, h, n, 0, true);
  } else {
    // Pieces inside [0, L]: the box itself and its parts beyond a wall folded back (mirror).
    const double pieces[3][2] = {{std::max(a, 0.0), std::min(b, length)},
                                 {0.0, a < 0.0 ? std::min(-a, length) : 0.0},
                                 {b > length ? std::max(2.0 * length - b, 0.0) : length, length}};
    for (const auto& pc : pieces) {
      if (!(pc[1] > pc[0])) continue;
      if (!normal) {
        overlap_cells(st, pc[0], pc[1], h, n, 0, false);
      } else if (n == 2) {
        add(st, 1, pc[1] - pc[0]);  // the one interior face owns the whole axis
      } else {
        // Interior faces 1..n−1; face k owns [(k − ½) h, (k + ½) h], the end faces also the half
        // cell next to the wall: shifted by h/2 these are cells 0..n−1 with cells 0 and n−1
        // merged into their neighbours (faces 1 and n−1).
        int tmp_count = 0;
        std::array<int, Stencil::kMax> tmp_node;
        std::array<double, Stencil::kMax> tmp_weight;
        overlap_cells({tmp_count, tmp_node.data(), tmp_weight.data()}, pc[0] + 0.5 * h,
                      std::min(pc[1] + 0.5 * h, length + 0.5 * h), h, n + 1, 0, false);
        for (int m = 0; m < tmp_count; ++m)
          add(st, std::clamp(tmp_node[static_cast<std::size_t>(m)], 1, n - 1),
              tmp_weight[static_cast<std::size_t>(m)]);
      }
    }
  }
  for (int m = 0; m < count; ++m) weight[m] /= side;
}

Stencil Mapper::stencil(int family, const Vec3& x, double d_p) const {
  SPOUTDEM_ASSERT(family >= -1 && family <= 2, "mapping family out of range");
  Stencil s;
  for (int axis = 0; axis < 3; ++axis) {
    const auto a = static_cast<std::size_t>(axis);
    axis_nodes(family == axis, axis, x[axis], d_p, s.count[a], s.node[a].data(),
               s.weight[a].data());
    if (s.count[a] == 0) {
      s.count = {0, 0, 0};
      return s;
    }
  }
  return s;
}

bool Mapper::compact_for(double d_max) const {
  switch (kernel_) {
    case MappingKernel::trilinear:
      return true;
    case MappingKernel::smooth:
      return width_cells_ <= 1.0;
    case MappingKernel::cube:
      for (int a = 0; a < 3; ++a)
        if (!grid_.collapsed(a) && !(box_side(a, d_max) <= grid_.h(a))) return false;
      return true;
  }
  return false;
}

namespace {

/// n mod m in [0, m) (the division only for a node outside [0, m)).
inline int wrap(int n, int m) {
  if (static_cast<unsigned>(n) < static_cast<unsigned>(m)) return n;
  return ((n % m) + m) % m;
}

/// The trilinear tent of Mapper::axis_nodes at y = x / h (− ½ for the centred set), k = ⌊y⌋,
/// with both nodes kept: a node that the clamp at a wall merges into its neighbour gets the
/// weights added as add() adds them, and the second slot keeps weight 0. lo: the first node with
/// an unknown.
inline NodePair tent(double y, int k, int n, bool periodic, int lo) {
  const double f = y - static_cast<double>(k);
  int n0 = k, n1 = k + 1;
  if (periodic) {
    n0 = wrap(n0, n);
    n1 = wrap(n1, n);
  } else {
    n0 = std::clamp(n0, lo, n - 1);
    n1 = std::clamp(n1, lo, n - 1);
  }
  double w0 = 1.0 - f, w1 = f;
  if (n0 == n1) {
    // add() skips a weight that is not > 0, so the merged node holds w0 + w1, w0 or w1: all
    // w0 + w1 with the skipped one taken as +0.
    w0 = (w0 > 0.0 ? w0 : 0.0) + (w1 > 0.0 ? w1 : 0.0);
    w1 = 0.0;
  }
  return {{n0, n1}, {w0, w1}};
}

/// What the trilinear tents need of one axis, copied out of the grid into locals (which the
/// compiler keeps in registers while it stores the stencil).
struct TentAxis {
  double h;
  int n;
  bool periodic, collapsed;
};

std::array<TentAxis, 3> tent_axes(const grid::StaggeredGrid& g) {
  std::array<TentAxis, 3> out;
  for (int a = 0; a < 3; ++a)
    out[static_cast<std::size_t>(a)] = {g.h(a), g.n(a), g.periodic(a), g.collapsed(a)};
  return out;
}

/// The trilinear compact stencil: one division per axis for both node sets (x / h − 0.0 is
/// x / h exactly).
inline void trilinear_stencil(const std::array<TentAxis, 3>& axes, const Vec3& x,
                              CompactStencil& out) {
  for (std::size_t a = 0; a < 3; ++a) {
    const TentAxis& ax = axes[a];
    if (ax.collapsed) {
      out[2 * a] = {{0, 0}, {1.0, 0.0}};
      out[2 * a + 1] = {{0, 0}, {1.0, 0.0}};  // the normal set of a collapsed axis is never used
      continue;
    }
    const double q = x[static_cast<Eigen::Index>(a)] / ax.h;
    // ⌊q⌋ by truncation and a correction below 0 (std::floor's value wherever the int conversion
    // of axis_nodes is defined); ⌊q − ½⌋ is ⌊q⌋ or one less, as q − ½ (rounded) lies in
    // [⌊q⌋ − ½, ⌊q⌋ + ½].
    const int t = static_cast<int>(q);
    const int kn = t - (q < static_cast<double>(t) ? 1 : 0);
    const double yc = q - 0.5;
    const int kc = kn - (yc < static_cast<double>(kn) ? 1 : 0);
    out[2 * a] = tent(yc, kc, ax.n, ax.periodic, 0);
    out[2 * a + 1] = tent(q, kn, ax.n, ax.periodic, 1);
  }
}

}  // namespace

bool Mapper::compact_stencil(const Vec3& x, double d_p, CompactStencil& out) const {
  if (kernel_ == MappingKernel::trilinear) {
    trilinear_stencil(tent_axes(grid_), x, out);
    return true;
  }
  for (int axis = 0; axis < 3; ++axis) {
    const auto a = static_cast<std::size_t>(axis);
    if (grid_.collapsed(axis)) {
      out[2 * a] = {{0, 0}, {1.0, 0.0}};
      out[2 * a + 1] = {{0, 0}, {1.0, 0.0}};  // the normal set of a collapsed axis is never used
      continue;
    }
    for (std::size_t set = 0; set < 2; ++set) {
      NodePair& pr = out[2 * a + set];
      int count = 0;
      std::array<int, Stencil::kMax> node;
      std::array<double, Stencil::kMax> weight;
      axis_nodes(set == 1, axis, x[axis], d_p, count, node.data(), weight.data());
      if (count > 2) return false;
      if (count == 0) {
        pr = {{0, 0}, {0.0, 0.0}};  // no weight at all (a position that is not a number)
      } else if (count == 1) {
        pr = {{node[0], node[0]}, {weight[0], 0.0}};
      } else {
        pr = {{node[0], node[1]}, {weight[0], weight[1]}};
      }
    }
  }
  return true;
}

void Mapper::stencils(const particles::ParticleStore& p, StepStencils& out) const {
  build(p, out, nullptr);
}

void Mapper::stencils(const particles::ParticleStore& p, StepStencils& out,
                      grid::Field& eps_p) const {
  build(p, out, &eps_p);
}

void Mapper::build(const particles::ParticleStore& p, StepStencils& out, grid::Field* eps_p) const {
  double d_max = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) d_max = std::max(d_max, p.diameter[i]);
  out.compact = compact_for(d_max);
  if (out.compact) {
    // One pass: each particle's compact stencil, and its volume spread at once (per-thread
    // partial fields with several threads, summed in thread order).
    out.pairs.resize(p.size());
    const double inv_cell = 1.0 / grid_.cell_volume();
    std::vector<char> ok(static_cast<std::size_t>(threads_), 1);
    auto range = [&](grid::Field* f, int c) {
      const parallel::Range r = parallel::chunk(p.size(), c, threads_);
      double* o = f != nullptr ? f->data().data() : nullptr;
      const detail::Layout cells = f != nullptr ? detail::layout(*f) : detail::Layout{};
      const bool trilinear = kernel_ == MappingKernel::trilinear;
      const std::array<TentAxis, 3> axes = tent_axes(grid_);
      for (std::size_t i = r.begin; i < r.end; ++i) {
        CompactStencil& s = out.pairs[i];
        if (trilinear) {
          trilinear_stencil(axes, p.position[i], s);
        } else if (!compact_stencil(p.position[i], p.diameter[i], s)) {
          ok[static_cast<std::size_t>(c)] = 0;
          return;
        }
        if (o == nullptr) continue;
        const double d = p.diameter[i];
        const double vp = std::numbers::pi / 6.0 * d * d * d;
        detail::for_each_node(s, -1, cells,
                              [&](std::ptrdiff_t at, double w) { o[at] += vp * w * inv_cell; });
      }
    };
    if (eps_p != nullptr) eps_p->fill(0.0);
    if (threads_ == 1 || eps_p == nullptr) {
      parallel::for_chunks(threads_, [&](int c) { range(eps_p, c); });
    } else {
      partial_.resize(static_cast<std::size_t>(threads_));
      parallel::for_chunks(threads_, [&](int c) {
        grid::Field& f = partial_[static_cast<std::size_t>(c)];
        if (f.data().size() != eps_p->data().size()) f = *eps_p;
        f.fill(0.0);
        range(&f, c);
      });
      std::vector<const grid::Field*> part;
      for (const grid::Field& f : partial_) part.push_back(&f);
      add_partials(part, *eps_p, threads_);
    }
    for (char good : ok) out.compact = out.compact && good != 0;
    if (out.compact) return;
  }
  // The general form (the smooth kernel, large cubes, or a box that rounding let cover three
  // nodes).
  out.compact = false;
  out.general.resize(p.size());
  parallel::for_each_index(threads_, p.size(), [&](std::size_t i) {
    for (int family = -1; family < 3; ++family)
      out.general[i][static_cast<std::size_t>(family + 1)] =
          stencil(family, p.position[i], p.diameter[i]);
  });
  if (eps_p != nullptr) solid_fraction(p, out, *eps_p);
}

void Mapper::solid_fraction(const particles::ParticleStore& p, const StepStencils& st,
                            grid::Field& eps_p) const {
  SPOUTDEM_ASSERT(st.size() == p.size(), "one set of stencils per particle");
  const double inv_cell = 1.0 / grid_.cell_volume();
  const detail::Layout cells = detail::layout(eps_p);
  auto spread_range = [&](grid::Field& f, parallel::Range r) {
    double* out = f.data().data();
    detail::for_each_particle(st, r.begin, r.end, [&](std::size_t i, const auto& s) {
      const double d = p.diameter[i];
      const double vp = std::numbers::pi / 6.0 * d * d * d;
      detail::for_each_node(s, -1, cells,
                            [&](std::ptrdiff_t at, double w) { out[at] += vp * w * inv_cell; });
    });
  };
  eps_p.fill(0.0);
  if (threads_ == 1) {
    spread_range(eps_p, {0, p.size()});
    return;
  }
  partial_.resize(static_cast<std::size_t>(threads_));
  parallel::for_chunks(threads_, [&](int c) {
    grid::Field& f = partial_[static_cast<std::size_t>(c)];
    if (f.data().size() != eps_p.data().size()) f = eps_p;
    f.fill(0.0);
    spread_range(f, parallel::chunk(p.size(), c, threads_));
  });
  std::vector<const grid::Field*> part;
  for (const grid::Field& f : partial_) part.push_back(&f);
  add_partials(part, eps_p, threads_);
}

void Mapper::diameter_moments(const particles::ParticleStore& p, const StepStencils& st,
                              grid::Field& m2, grid::Field& m3) const {
  SPOUTDEM_ASSERT(st.size() == p.size(), "one set of stencils per particle");
  SPOUTDEM_ASSERT(m2.interior() == grid_.cell_extent() && m3.interior() == grid_.cell_extent(),
                  "diameter moments of another grid");
  const detail::Layout cells = detail::layout(m2);  // m3's too: the same shape
  auto spread_range = [&](grid::Field& f2, grid::Field& f3, parallel::Range r) {
    double* o2 = f2.data().data();
    double* o3 = f3.data().data();
    detail::for_each_particle(st, r.begin, r.end, [&](std::size_t i, const auto& s) {
      const double d = p.diameter[i];
      const double d2 = d * d;
      const double d3 = d2 * d;
      detail::for_each_node(s, -1, cells, [&](std::ptrdiff_t at, double w) {
        o2[at] += w * d2;
        o3[at] += w * d3;
      });
    });
  };
  m2.fill(0.0);
  m3.fill(0.0);
  if (threads_ == 1) {
    spread_range(m2, m3, {0, p.size()});
    return;
  }
  moment_partial_.resize(2 * static_cast<std::size_t>(threads_));
  parallel::for_chunks(threads_, [&](int c) {
    grid::Field& f2 = moment_partial_[2 * static_cast<std::size_t>(c)];
    grid::Field& f3 = moment_partial_[2 * static_cast<std::size_t>(c) + 1];
    if (f2.data().size() != m2.data().size()) f2 = f3 = m2;
    f2.fill(0.0);
    f3.fill(0.0);
    spread_range(f2, f3, parallel::chunk(p.size(), c, threads_));
  });
  std::vector<const grid::Field*> part2, part3;
  for (std::size_t t = 0; t < moment_partial_.size(); t += 2) {
    part2.push_back(&moment_partial_[t]);
    part3.push_back(&moment_partial_[t + 1]);
  }
  add_partials(part2, m2, threads_);
  add_partials(part3, m3, threads_);
}

void add_partials(const std::vector<const grid::Field*>& partial, grid::Field& out, int threads) {
  auto& o = out.data();
  // Cells split across threads; each cell sums the partials in thread order.
  parallel::for_chunks(threads, [&](int c) {
    const parallel::Range r = parallel::chunk(o.size(), c, threads);
    for (std::size_t t = 0; t < static_cast<std::size_t>(threads); ++t) {
      const auto& q = partial[t]->data();
      for (std::size_t k = r.begin; k < r.end; ++k) o[k] += q[k];
    }
  });
}

void Mapper::spread(int family, const Stencil& st, double value, grid::Field& f) const {
  const bool dup = family >= 0 && grid_.periodic(family);
  const int last = family >= 0 ? grid_.n(family) : 0;
  st.for_each([&](int a, int b, int c, double w) {
    f(a, b, c) += value * w;
    if (dup) {
      std::array<int, 3> k = {a, b, c};
      if (k[family] == 0) {
        k[family] = last;
        f(k[0], k[1], k[2]) += value * w;  // the periodic duplicate of face 0
      }
    }
  });
}

double Mapper::gather(const Stencil& st, const grid::Field& f) {
  double sum = 0.0;
  st.for_each([&](int a, int b, int c, double w) { sum += w * f(a, b, c); });
  return sum;
}

Vec3 Mapper::velocity(const ParticleStencils& st, const grid::FaceFields& u) {
  return Vec3(gather(st[1], u[0]), gather(st[2], u[1]), gather(st[3], u[2]));
}

Vec3 Mapper::velocity(const CompactStencil& s, const grid::FaceFields& u) const {
  Vec3 v;
  for (int d = 0; d < 3; ++d) {
    const grid::Field& f = u[static_cast<std::size_t>(d)];
    const double* in = f.data().data();
    double sum = 0.0;
    detail::for_each_node(s, d, detail::layout(f, !grid_.collapsed(d)),
                          [&](std::ptrdiff_t at, double w) { sum += w * in[at]; });
    v[d] = sum;
  }
  return v;
}

void Mapper::solid_fraction(const particles::ParticleStore& p, grid::Field& eps_p) const {
  eps_p.fill(0.0);
  const double inv_cell = 1.0 / grid_.cell_volume();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = p.diameter[i];
    const double vp = std::numbers::pi / 6.0 * d * d * d;
    stencil(-1, p.position[i], d).for_each([&](int a, int b, int c, double w) {
      eps_p(a, b, c) += vp * w * inv_cell;
    });
  }
}

void Mapper::spread(int family, const Vec3& x, double d_p, double value, grid::Field& f) const {
  spread(family, stencil(family, x, d_p), value, f);
}

double Mapper::gather(int family, const Vec3& x, double d_p, const grid::Field& f) const {
  return gather(stencil(family, x, d_p), f);
}

Vec3 Mapper::velocity(const grid::FaceFields& u, const Vec3& x, double d_p) const {
  CompactStencil s;
  if (compact_for(d_p) && compact_stencil(x, d_p, s)) return velocity(s, u);
  return Vec3(gather(0, x, d_p, u[0]), gather(1, x, d_p, u[1]), gather(2, x, d_p, u[2]));
}

std::int64_t void_fraction(const grid::Field& eps_p, double min_eps_f, grid::Field& eps_f) {
  std::int64_t clipped = 0;
  const auto& n = eps_p.interior();
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        double e = 1.0 - eps_p(i, j, k);
        if (e < min_eps_f) {
          e = min_eps_f;
          ++clipped;
        }
        eps_f(i, j, k) = e;
      }
  return clipped;
}

}  // namespace spoutdem::coupling

#include "spoutdem/coupling/mapping.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "spoutdem/core/error.hpp"
#include "spoutdem/core/parallel.hpp"

namespace spoutdem::coupling {
namespace {

/// Adds weight w to node k of one axis of s (merging a node already listed).
void add(Stencil& s, int axis, int k, double w) {
  if (!(w > 0.0)) return;
  int& n = s.count[axis];
  for (int m = 0; m < n; ++m) {
    if (s.node[axis][m] == k) {
      s.weight[axis][m] += w;
      return;
    }
  }
  if (n == Stencil::kMax)
    throw RuntimeError("mapping: a particle covers more than " + std::to_string(Stencil::kMax) +
                       " grid nodes along one axis; use a finer kernel or coarser cells");
  s.node[axis][n] = k;
  s.weight[axis][n] = w;
  ++n;
}

/// Overlaps of the piece [p, q] ⊂ [0, L] with control intervals [k h, (k + 1) h], k = 0..m−1,
/// added to nodes k + shift (mod m if wrap).
void overlap_cells(Stencil& s, int axis, double p, double q, double h, int m, int shift,
                   bool wrap) {
  if (!(q > p)) return;
  const int k0 = std::clamp(static_cast<int>(std::floor(p / h)), 0, m - 1);
  const int k1 = std::clamp(static_cast<int>(std::floor(q / h)), 0, m - 1);
  for (int k = k0; k <= k1; ++k) {
    const double lo = k * h, hi = k == m - 1 ? m * h : (k + 1) * h;
    const double w = std::min(q, hi) - std::max(p, lo);
    int node = k + shift;
    if (wrap) node = ((node % m) + m) % m;
    add(s, axis, node, w);
  }
}

}  // namespace

Mapper::Mapper(const grid::StaggeredGrid& grid, config::MappingKernel kernel, double width_cells)
    : grid_(grid), kernel_(kernel), width_cells_(width_cells) {
  if (!(width_cells >= 1.0 && width_cells <= 5.0))
    throw InputError("/gas/mapping_width_cells", std::to_string(width_cells), "must be in [1, 5]");
}

double Mapper::box_side(int axis, double d_p) const {
  const double h = grid_.h(axis);
  double s = h;
  switch (kernel_) {
    case config::MappingKernel::trilinear:
      s = h;
      break;
    case config::MappingKernel::cube:
      s = std::cbrt(std::numbers::pi / 6.0) * d_p;
      break;
    case config::MappingKernel::smooth:
      s = width_cells_ * h;
      break;
  }
  return std::min(s, grid_.n(axis) * h);  // at most the whole axis: one fold at each wall
}

void Mapper::axis_weights(int family, int axis, double x, double d_p, Stencil& st) const {
  const int n = grid_.n(axis);
  const double h = grid_.h(axis);
  const double length = n * h;
  const bool normal = family == axis;
  if (grid_.collapsed(axis)) {
    if (!normal) add(st, axis, 0, 1.0);
    return;  // the faces normal to a collapsed axis carry no unknown
  }
  if (kernel_ == config::MappingKernel::trilinear) {
    // The box of side h in closed form: the tent over the two nearest nodes (positions
    // (k + ½) h for cells and tangential faces, k h for normal faces). A node beyond a wall is
    // the mirror of its neighbour inside (the fold), a wall face merges into the interior face
    // next to it, a periodic axis wraps: the same weights as the general overlap below.
    const double y = x / h - (normal ? 0.0 : 0.5);
    const double k0 = std::floor(y);
    const double f = y - k0;
    const int k = static_cast<int>(k0);
    auto place = [&](int node, double w) {
      if (grid_.periodic(axis)) {
        node = ((node % n) + n) % n;
      } else if (normal) {
        node = std::clamp(node, 1, n - 1);
      } else {
        node = std::clamp(node, 0, n - 1);
      }
      add(st, axis, node, w);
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
    overlap_cells(st, axis, p, std::min(q, length), h, n, 0, true);
    if (q > length) overlap_cells(st, axis, 0.0, q - length, h, n, 0, true);
  } else {
    // Pieces inside [0, L]: the box itself and its parts beyond a wall folded back (mirror).
    const double pieces[3][2] = {{std::max(a, 0.0), std::min(b, length)},
                                 {0.0, a < 0.0 ? std::min(-a, length) : 0.0},
                                 {b > length ? std::max(2.0 * length - b, 0.0) : length, length}};
    for (const auto& pc : pieces) {
      if (!(pc[1] > pc[0])) continue;
      if (!normal) {
        overlap_cells(st, axis, pc[0], pc[1], h, n, 0, false);
      } else if (n == 2) {
        add(st, axis, 1, pc[1] - pc[0]);  // the one interior face owns the whole axis
      } else {
        // Interior faces 1..n−1; face k owns [(k − ½) h, (k + ½) h], the end faces also the half
        // cell next to the wall: shifted by h/2 these are cells 0..n−1 with cells 0 and n−1
        // merged into their neighbours (faces 1 and n−1).
        Stencil tmp;
        overlap_cells(tmp, axis, pc[0] + 0.5 * h, std::min(pc[1] + 0.5 * h, length + 0.5 * h), h,
                      n + 1, 0, false);
        for (int m = 0; m < tmp.count[axis]; ++m)
          add(st, axis, std::clamp(tmp.node[axis][m], 1, n - 1), tmp.weight[axis][m]);
      }
    }
  }
  for (int m = 0; m < st.count[axis]; ++m) st.weight[axis][m] /= side;
}

Stencil Mapper::stencil(int family, const Vec3& x, double d_p) const {
  SPOUTDEM_ASSERT(family >= -1 && family <= 2, "mapping family out of range");
  Stencil s;
  for (int axis = 0; axis < 3; ++axis) {
    axis_weights(family, axis, x[axis], d_p, s);
    if (s.count[axis] == 0) {
      s.count = {0, 0, 0};
      return s;
    }
  }
  return s;
}

void Mapper::stencils(const particles::ParticleStore& p, std::vector<ParticleStencils>& out) const {
  out.resize(p.size());
  parallel::for_each_index(threads_, p.size(), [&](std::size_t i) {
    for (int family = -1; family < 3; ++family)
      out[i][static_cast<std::size_t>(family + 1)] = stencil(family, p.position[i], p.diameter[i]);
  });
}

void Mapper::solid_fraction(const particles::ParticleStore& p,
                            const std::vector<ParticleStencils>& st, grid::Field& eps_p) const {
  SPOUTDEM_ASSERT(st.size() == p.size(), "one set of stencils per particle");
  const double inv_cell = 1.0 / grid_.cell_volume();
  auto spread_range = [&](grid::Field& f, parallel::Range r) {
    for (std::size_t i = r.begin; i < r.end; ++i) {
      const double d = p.diameter[i];
      const double vp = std::numbers::pi / 6.0 * d * d * d;
      st[i][0].for_each([&](int a, int b, int c, double w) { f(a, b, c) += vp * w * inv_cell; });
    }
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

// Private to coupling: the loops over the nodes of one particle's stencil as flat field offsets,
// for the compact and the general form, in the order of Stencil::for_each (z outer, x inner) and
// with the weight formed as w_x w_y w_z in that order, so both forms and every pass (spread,
// gather) produce the same bits as the general Stencil::for_each.
#pragma once

#include <array>
#include <cstddef>
#include <cstring>

#include "spoutdem/coupling/mapping.hpp"

namespace spoutdem::coupling::detail {

/// Where the fields of one family (cell centres or one face family, all of one shape) hold node
/// (i, j, k): origin + i sx + j sy + k sz (sx = 2 for the buffers of value pairs). active: the
/// family has unknowns (not the faces normal to a collapsed axis).
struct Layout {
  std::ptrdiff_t origin = 0, sx = 1, sy = 0, sz = 0;
  bool active = true;
};

inline Layout layout(const grid::Field& f, bool active = true) {
  return {static_cast<std::ptrdiff_t>(f.index(0, 0, 0)), 1, f.stride(1), f.stride(2), active};
}

/// Calls f(flat, w) for the 2 × 2 × 2 nodes of family `family` (−1: cell centres); nothing for an
/// inactive family. (w_x w_y is formed once per pair, then times w_z: the same rounding.)
template <class F>
inline void for_each_node(const CompactStencil& s, int family, const Layout& l, F&& f) {
  if (!l.active) return;
  const NodePair& x = s[family == 0 ? 1 : 0];
  const NodePair& y = s[family == 1 ? 3 : 2];
  const NodePair& z = s[family == 2 ? 5 : 4];
  const double wxy[2][2] = {{x.weight[0] * y.weight[0], x.weight[1] * y.weight[0]},
                            {x.weight[0] * y.weight[1], x.weight[1] * y.weight[1]}};
  const std::ptrdiff_t xo[2] = {x.node[0] * l.sx, x.node[1] * l.sx};
  for (int c = 0; c < 2; ++c)
    for (int b = 0; b < 2; ++b) {
      const std::ptrdiff_t row = l.origin + y.node[b] * l.sy + z.node[c] * l.sz;
      for (int a = 0; a < 2; ++a) f(row + xo[a], wxy[b][a] * z.weight[c]);
    }
}

/// The same for the general form (the family's Stencil; empty for an inactive family).
template <class F>
inline void for_each_node(const ParticleStencils& st, int family, const Layout& l, F&& f) {
  const Stencil& s = st[static_cast<std::size_t>(family + 1)];
  for (int c = 0; c < s.count[2]; ++c)
    for (int b = 0; b < s.count[1]; ++b) {
      const std::ptrdiff_t row = l.origin + s.node[1][b] * l.sy + s.node[2][c] * l.sz;
      for (int a = 0; a < s.count[0]; ++a)
        f(row + s.node[0][a] * l.sx, s.weight[0][a] * s.weight[1][b] * s.weight[2][c]);
    }
}

/// Two doubles side by side (a GCC/Clang vector: one SSE2 register on x86-64, element-wise
/// arithmetic elsewhere). Every operation on it is the same IEEE operation on each lane, so a pair
/// computes the bits its two scalars would.
using Pair2 = double __attribute__((vector_size(16)));

inline Pair2 load2(const double* p) {
  Pair2 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store2(double* p, Pair2 v) {
  std::memcpy(p, &v, sizeof v);
}

/// The nodes of one family of a compact stencil as flat offsets and weights, formed once and
/// visited several times (a gather and then a spread at the same nodes). The weight comes as a
/// pair (w, w) for the interleaved buffers.
class CompactNodes {
 public:
  CompactNodes(const CompactStencil& s, int family, const Layout& l) : active_(l.active) {
    std::size_t n = 0;
    for_each_node(s, family, l, [&](std::ptrdiff_t at, double w) {
      at_[n] = at;
      w_[n] = Pair2{w, w};
      ++n;
    });
  }
  /// f(flat, (w, w)) for the 8 nodes; nothing for an inactive family.
  template <class F>
  void for_each_pair(F&& f) const {
    if (!active_) return;
    for (std::size_t n = 0; n < 8; ++n) f(at_[n], w_[n]);
  }

 private:
  std::array<std::ptrdiff_t, 8> at_;
  std::array<Pair2, 8> w_;
  bool active_;
};

/// The general form's counterpart of CompactNodes: visits the stencil each time.
class GeneralNodes {
 public:
  GeneralNodes(const ParticleStencils& s, int family, const Layout& l)
      : s_(s), family_(family), l_(l) {}
  template <class F>
  void for_each_pair(F&& f) const {
    for_each_node(s_, family_, l_, [&](std::ptrdiff_t at, double w) { f(at, Pair2{w, w}); });
  }

 private:
  const ParticleStencils& s_;
  int family_;
  Layout l_;
};

inline CompactNodes family_nodes(const CompactStencil& s, int family, const Layout& l) {
  return {s, family, l};
}
inline GeneralNodes family_nodes(const ParticleStencils& s, int family, const Layout& l) {
  return {s, family, l};
}

/// Calls f(stencil of particle i) for i in [begin, end) with whichever form st holds.
template <class F>
inline void for_each_particle(const StepStencils& st, std::size_t begin, std::size_t end, F&& f) {
  if (st.compact) {
    for (std::size_t i = begin; i < end; ++i) f(i, st.pairs[i]);
  } else {
    for (std::size_t i = begin; i < end; ++i) f(i, st.general[i]);
  }
}

/// Face n_d of a periodic family d is the duplicate of face 0: copies face 0 onto it (the bulk
/// spreads leave the duplicate alone and call this once at the end; the duplicate then holds the
/// same sums, in the same order, as face 0).
void copy_periodic_duplicate(const grid::StaggeredGrid& g, int d, grid::Field& f);

}  // namespace spoutdem::coupling::detail

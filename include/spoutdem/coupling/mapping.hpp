// Particle–grid mapping (docs/model.md §6): one kernel D maps particle volume to the solid fraction
// at cell centres and particle reaction forces to each staggered face family, and the same weights
// interpolate gas velocity (and any face or cell field) back to the particle, so the momentum a
// particle receives is exactly the momentum taken from the gas. Every kernel is a partition of
// unity over the nodes of its family that carry unknowns, walls included:
//
//   the particle is smeared over an axis-aligned box of side s centred on it (per axis an
//   interval [x − s/2, x + s/2]); a node's weight is the overlap of that box with the node's
//   control box, divided by s³. Control boxes tile the domain exactly: cells are their own; a
//   face's box spans half a cell on each side, the two faces on a wall have no unknown and their
//   half cells are merged into the neighbouring interior face. The part of the box beyond a wall
//   is folded back inside (mirror), so nothing is lost; on a periodic axis it wraps.
//
// Kernels (MappingKernel): trilinear, s = h per axis (the box overlap of a cell-sized
// cube is exactly the trilinear "cloud-in-cell" tent); cube, s = the particle's volume-equivalent
// edge (π/6)^(1/3) d_p (the particle's own overlap with the cells, sharp when d_p < h); smooth,
// s = w h, w = gas.mapping_width_cells in [1, 5] (a wide trapezoid spreading over
// w + 1 nodes per axis at most, for cells not much larger than the
// particles). A collapsed axis (one cell) has a single node of weight 1 and no normal faces.
// Lengths in m.
//
// A weight is a product of three per-axis weights, and along axis a only two node sets occur: the
// centred nodes (k + ½) h_a of the cell centres and of the two face families tangential to a, and
// the normal nodes k h_a of the faces of family a. The per-step stencils (StepStencils) store the
// weights of each particle once per axis and node set, shared by the four families. With at most
// two nodes per axis (trilinear always; cube while s ≤ h on every axis, i.e. d_p ≤ 1.24 h; smooth
// at w = 1) they are the compact form: two (node, weight) pairs per axis and set, 144 bytes per
// particle; otherwise the general Stencil of every family. Both give the same weights (the
// compact form is built by the same arithmetic, a fold that lands both nodes on one keeps the
// second with weight 0), so both forms map and interpolate to the same bits.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "spoutdem/core/vec3.hpp"
#include "spoutdem/grid/field.hpp"
#include "spoutdem/grid/staggered_grid.hpp"
#include "spoutdem/particles/particle_store.hpp"

namespace spoutdem::coupling {

/// The mapping kernels of this header (the manifest's /gas/mapping_kernel).
enum class MappingKernel { trilinear, cube, smooth };

/// The nodes and weights of one particle for one family: per axis up to kMax nodes.
struct Stencil {
  // 6 covers every kernel here: the smooth box (at most 5 h) spans at most 6 nodes, trilinear 2,
  // the cube kernel 2 while d_p < 1.24 h (the set-up check asks for h >= 1.5 d_p); folds merge into
  // them.
  static constexpr int kMax = 6;
  std::array<int, 3> count = {0, 0, 0};
  // Only the first count[a] entries of each axis are meaningful (left uninitialised).
  std::array<std::array<int, kMax>, 3> node;
  std::array<std::array<double, kMax>, 3> weight;

  /// Calls f(i, j, k, w) for every node with a nonzero weight.
  template <class F>
  void for_each(F&& f) const {
    for (int c = 0; c < count[2]; ++c)
      for (int b = 0; b < count[1]; ++b)
        for (int a = 0; a < count[0]; ++a)
          f(node[0][a], node[1][b], node[2][c], weight[0][a] * weight[1][b] * weight[2][c]);
  }
};

/// The general stencils of one particle: [0] cell centres, [1 + d] the faces of family d.
using ParticleStencils = std::array<Stencil, 4>;

/// Two nodes of one axis and their weights (compact stencils). Where a fold or the clamp at a wall
/// lands both on one node, node[1] == node[0] and weight[1] == 0, so every loop visits exactly two
/// nodes per axis. On a collapsed axis: node 0, weights (1, 0).
struct NodePair {
  std::array<std::int32_t, 2> node;
  std::array<double, 2> weight;
};

/// One particle's compact stencil: [2 a] the centred nodes of axis a (cell centres and the face
/// families tangential to a), [2 a + 1] its normal nodes (the faces of family a; unused where a is
/// collapsed). Family f (−1 cells, 0–2 faces) takes the normal set on axis f, the centred set on
/// the others.
using CompactStencil = std::array<NodePair, 6>;

/// Calls f(i, j, k, w) for the 2 × 2 × 2 nodes of family `family` (−1 cell centres, 0–2 faces; a
/// family with unknowns) of a compact stencil, in the order of Stencil::for_each and with its
/// weights w_x w_y w_z (the slots of weight 0 included).
template <class F>
void for_each(const CompactStencil& s, int family, F&& f) {
  const NodePair& x = s[family == 0 ? 1 : 0];
  const NodePair& y = s[family == 1 ? 3 : 2];
  const NodePair& z = s[family == 2 ? 5 : 4];
  for (int c = 0; c < 2; ++c)
    for (int b = 0; b < 2; ++b)
      for (int a = 0; a < 2; ++a)
        f(x.node[a], y.node[b], z.node[c], x.weight[a] * y.weight[b] * z.weight[c]);
}

/// Every particle's stencils for one flow step (store order), computed once by Mapper::stencils and
/// reused by every gather and spread of the step (positions do not change between the mapping and
/// the relaxation). Buffers are kept between steps.
struct StepStencils {
  bool compact = false;                   ///< which of the two vectors holds them
  std::vector<CompactStencil> pairs;      ///< compact form
  std::vector<ParticleStencils> general;  ///< general form
  std::size_t size() const { return compact ? pairs.size() : general.size(); }
};

class Mapper {
 public:
  /// width_cells: the smooth kernel's box side in cells (1–5; gas.mapping_width_cells).
  Mapper(const grid::StaggeredGrid& grid, MappingKernel kernel, double width_cells);

  /// Threads of the per-particle loops (numerics.threads; 1 by default). Spreads sum per-thread
  /// partial fields in thread order: the same count gives the same bits (core/parallel.hpp).
  void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }
  int threads() const { return threads_; }
  const grid::StaggeredGrid& grid() const { return grid_; }

  /// family −1: cell centres; 0, 1, 2: the faces normal to that axis. The face family normal to a
  /// collapsed axis has no unknowns: its stencil is empty.
  Stencil stencil(int family, const Vec3& x, double d_p) const;
  /// The compact stencil of a particle; false (out unspecified) where the kernel covers more than
  /// two nodes along some axis for this diameter.
  bool compact_stencil(const Vec3& x, double d_p, CompactStencil& out) const;
  /// Whether every particle of diameter at most d_max has a compact stencil (the kernel's box
  /// side is at most a cell on every axis that is not collapsed).
  bool compact_for(double d_max) const;

  /// The stencils of every particle of p for one step: the compact form where compact_for holds
  /// for the largest diameter (and no particle's stencil covers a third node), else the general
  /// form. Threads split the particles into fixed chunks (set_threads).
  void stencils(const particles::ParticleStore& p, StepStencils& out) const;
  /// The same and, in the same pass over the particles, the solid fraction ε_p (as
  /// solid_fraction) written into eps_p.
  void stencils(const particles::ParticleStore& p, StepStencils& out, grid::Field& eps_p) const;

  /// Solid volume fraction ε_p at cell centres (Σ V_p D / V_cell), written into eps_p.
  void solid_fraction(const particles::ParticleStore& p, grid::Field& eps_p) const;
  /// The same with the step's stencils.
  void solid_fraction(const particles::ParticleStore& p, const StepStencils& st,
                      grid::Field& eps_p) const;

  /// The diameter moments at cell centres with the cell weights of solid_fraction and the step's
  /// stencils: m2 = Σ_i w_ic d_i², m3 = Σ_i w_ic d_i³ (m², m³; not divided by the cell volume,
  /// so (π/6) m3 / V_cell is ε_p). Gathered back to a particle with the same weights, their ratio
  /// Σ w m3 / Σ w m2 is the local Sauter mean diameter (Beetstra's polydisperse drag). m2 and m3
  /// are cell fields of this grid. Threads as solid_fraction (per-thread partials summed in
  /// thread order: the same count gives the same bits).
  void diameter_moments(const particles::ParticleStore& p, const StepStencils& st, grid::Field& m2,
                        grid::Field& m3) const;

  /// Adds value × weight to every node of the family (spreads a particle quantity; divide by the
  /// cell volume for a density). Keeps a periodic family's duplicate face in step.
  void spread(int family, const Vec3& x, double d_p, double value, grid::Field& f) const;
  /// Σ weight × f over the nodes (interpolation with the same weights).
  double gather(int family, const Vec3& x, double d_p, const grid::Field& f) const;
  /// The gas velocity at a particle: each component gathered from its face family (through the
  /// compact stencil where it applies: the same weights).
  Vec3 velocity(const grid::FaceFields& u, const Vec3& x, double d_p) const;

  /// Spread and gather with a precomputed stencil of the family.
  void spread(int family, const Stencil& s, double value, grid::Field& f) const;
  static double gather(const Stencil& s, const grid::Field& f);
  static Vec3 velocity(const ParticleStencils& s, const grid::FaceFields& u);
  /// The gas velocity with a compact stencil (grid: the mapper's, for the collapsed families).
  Vec3 velocity(const CompactStencil& s, const grid::FaceFields& u) const;

 private:
  /// Nodes and weights along one axis for the normal or the centred node set (count ≤ kMax).
  void axis_nodes(bool normal, int axis, double x, double d_p, int& count, int* node,
                  double* weight) const;
  double box_side(int axis, double d_p) const;
  void build(const particles::ParticleStore& p, StepStencils& out, grid::Field* eps_p) const;

  const grid::StaggeredGrid& grid_;
  MappingKernel kernel_;
  double width_cells_;
  int threads_ = 1;
  mutable std::vector<grid::Field> partial_;         ///< per-thread spread buffers
  mutable std::vector<grid::Field> moment_partial_;  ///< per thread: m2, m3 (diameter_moments)
};

/// out += Σ_t *partial[t] for t = 0 … threads − 1, in that order at every point.
void add_partials(const std::vector<const grid::Field*>& partial, grid::Field& out, int threads);

/// Gas volume fraction ε_f = 1 − ε_p clipped below at min_eps_f; returns how many cells were
/// clipped (a diagnostic: the particles are packed denser than the floor allows there).
std::int64_t void_fraction(const grid::Field& eps_p, double min_eps_f, grid::Field& eps_f);

}  // namespace spoutdem::coupling

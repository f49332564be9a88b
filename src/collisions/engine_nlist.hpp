// Private to the collisions module: the neighbour-list variant of the engine's per-step state
// (Donev, Torquato & Stillinger, J. Comput. Phys. 202 (2005) 737, "bounding neighbourhoods").
// Each sphere owns a neighbourhood: a ball of radius skin/2 around a centre c_i (its position
// when the neighbourhood was last built), which its centre never leaves. Two spheres can only
// touch while their neighbourhoods overlap (|c_i − c_k| < R_i + R_k + skin), so each sphere
// predicts collisions against its neighbour list only, kept symmetric; the events per sphere are
// its earliest pair or wall collision and the moment its centre reaches the neighbourhood's
// edge, at which the neighbourhood is rebuilt around the current position from a cell list of
// centres (cell edge ≥ d_max + skin, 27 cells). In a dense bed a sphere moves far less than the
// skin in a flow step, so it tests ~8 neighbours instead of the ~30–80 spheres of its 27 cells.
// Same event semantics, rules, tie-breaking, TC model, cap and diagnostics as EngineState.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "flight_set.hpp"

namespace spoutdem::collisions::detail {

class NlistState : public FlightSet {
 public:
  NlistState(const geometry::Vessel& vessel, const EngineParams& params);

  void load(const particles::ParticleStore& p, double t0, double dt, bool predict);
  StepStats finish(particles::ParticleStore& p);
  std::uint64_t count_overlaps();

  double key(std::uint32_t i) const { return best_[i].t < exit_[i] ? best_[i].t : exit_[i]; }
  Rekeyed execute(std::uint32_t i, double t);

 private:
  void predict(std::uint32_t i, double now);
  void predict_exit(std::uint32_t i, double now);
  void rebuild(std::uint32_t i, double t);
  /// Adds i to the lists of every sphere whose neighbourhood overlaps its own, and them to its
  /// list (with higher_only, only spheres of higher index: the initial build).
  void link(std::uint32_t i, bool higher_only);
  void do_wall(std::uint32_t i, std::uint32_t code, double t);
  std::uint32_t cell_of_centre(std::uint32_t i) const;
  bool neighbourhoods_overlap(std::uint32_t i, std::uint32_t k) const;

  CellList cells_;
  double skin_ = 0.0;   // neighbourhood diameter of a centre (m)
  double half2_ = 0.0;  // (skin/2)²

  // Per sphere, in internal order, beside FlightSet's.
  std::vector<double> exit_;  // time the centre reaches the neighbourhood's edge
  std::vector<std::array<double, 3>> centre_;
  std::vector<std::uint32_t> cell_;
  std::vector<std::vector<std::uint32_t>> nbr_;
};

}  // namespace spoutdem::collisions::detail

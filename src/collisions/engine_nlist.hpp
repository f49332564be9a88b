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

#include "engine_state.hpp"

namespace spoutdem::collisions::detail {

class NlistState {
 public:
  NlistState(const geometry::Vessel& vessel, const EngineParams& params);

  void load(const particles::ParticleStore& p, double t0, double dt, bool predict);
  StepStats finish(particles::ParticleStore& p);
  std::uint64_t count_overlaps();

  std::uint32_t size() const { return static_cast<std::uint32_t>(flight_.size()); }
  double end() const { return tend_; }
  double key(std::uint32_t i) const { return best_[i].t < exit_[i] ? best_[i].t : exit_[i]; }
  Rekeyed execute(std::uint32_t i, double t);

  void set_log(std::vector<EventRecord>* log) { log_ = log; }
  const GridGeometry& grid() const { return g_; }

 private:
  static constexpr std::uint8_t kFrozen = 2;

  void predict(std::uint32_t i, double now);
  void predict_exit(std::uint32_t i, double now);
  void rebuild(std::uint32_t i, double t);
  void build_list(std::uint32_t i);
  void advance_to(std::uint32_t i, double t);
  void do_pair(std::uint32_t i, std::uint32_t j, double t);
  void do_wall(std::uint32_t i, std::uint32_t code, double t);
  void after_collision(std::uint32_t i, double t, EventKind kind, std::uint32_t partner);
  void freeze(std::uint32_t i, double t, EventKind kind, std::uint32_t partner);
  std::uint32_t cell_of_centre(std::uint32_t i) const;
  bool neighbourhoods_overlap(std::uint32_t i, std::uint32_t k) const;

  geometry::Vessel vessel_;
  EngineParams params_;
  GridGeometry g_;
  Images img_;
  CellList cells_;
  double t0_ = 0.0, tend_ = 0.0;
  double skin_ = 0.0;   // neighbourhood diameter of a centre (m)
  double half2_ = 0.0;  // (skin/2)²

  std::vector<Flight> flight_;
  std::vector<Best> best_;
  std::vector<double> exit_;  // time the centre reaches the neighbourhood's edge
  std::vector<std::array<double, 3>> centre_;
  std::vector<std::uint32_t> cell_;
  std::vector<std::vector<std::uint32_t>> nbr_;
  std::vector<std::uint32_t> ver_, last_, nev_;
  std::vector<std::uint8_t> flags_, touched_;
  std::vector<Vec3> omega_, saved_v_;
  std::vector<double> mass_, tlast_;
  std::vector<std::uint32_t> orig_;

  StepStats stats_;
  std::vector<EventRecord>* log_ = nullptr;
};

}  // namespace spoutdem::collisions::detail

// Private to the collisions module: the engine's struct-of-arrays state for one flow step and the
// operations on one sphere (predict, execute a pair / wall / crossing event). The queue is not
// part of it: execute() reports which spheres got a new key and the scheduling loop
// (event_engine.cpp) re-keys them in whichever queue it runs. Internal times are relative to
// the start of the step (τ = t − t0 ∈ [0, dt]), which keeps them exact and small.
#pragma once

#include <cstdint>
#include <vector>

#include "flight_set.hpp"
#include "spoutdem/collisions/cell_list.hpp"
#include "spoutdem/collisions/event_engine.hpp"
#include "spoutdem/collisions/prediction.hpp"
#include "spoutdem/core/vec3.hpp"

namespace spoutdem::collisions::detail {

/// Cell range of a sphere: lo = hi = its cell for a small sphere, its bounding box (cell
/// coordinates, unwrapped on periodic axes) for a large one.
struct Box {
  int lo[3];
  int hi[3];
};

class EngineState : public FlightSet {
 public:
  EngineState(const geometry::Vessel& vessel, const EngineParams& params);

  /// Rebuilds everything from p for the step [t0, t0 + dt]; with `predict`, every sphere's
  /// first events too.
  void load(const particles::ParticleStore& p, double t0, double dt, bool predict);
  /// Synchronises every sphere at the end of the step and writes the state back into p.
  StepStats finish(particles::ParticleStore& p);
  /// Overlaps at the current (synchronised) positions.
  std::uint64_t count_overlaps();

  double key(std::uint32_t i) const { return best_[i].t < cross_[i] ? best_[i].t : cross_[i]; }
  /// Executes the earliest event of sphere i, due at τ = t.
  Rekeyed execute(std::uint32_t i, double t);

 private:
  static constexpr std::uint8_t kLarge = 1;  // kFrozen (2) is FlightSet's

  void predict(std::uint32_t i, double now);
  void consider(std::uint32_t i, std::uint32_t k, double now, Best& b) const;
  void consider_walls(std::uint32_t i, double now, Best& b) const;
  void predict_crossing(std::uint32_t i, double now);
  void do_wall(std::uint32_t i, std::uint32_t code, double t);
  void do_crossing_small(std::uint32_t i, double t);
  void do_crossing_large(std::uint32_t i, double t);
  void register_layer(std::uint32_t i, int axis, int layer, bool add);
  void set_box(std::uint32_t i);

  /// Calls f(k) once for every candidate partner k ≠ i listed in the cells [lo, hi] (per
  /// axis, unwrapped on periodic axes): the small spheres of those cells if Smalls, the
  /// registered large spheres (deduplicated) if Larges.
  template <bool Smalls, bool Larges, class F>
  void scan(std::uint32_t i, const int lo[3], const int hi[3], F&& f);
  /// All candidates of i: its 27 cells (small) or its box grown by one cell (large).
  template <class F>
  void scan_all(std::uint32_t i, F&& f);

  CellList cells_;
  double margin_ = 0.0;  // bounding-box safety margin of large spheres
  std::uint32_t stamp_ = 0;

  // Per sphere, in internal order, beside FlightSet's.
  std::vector<double> cross_;        // next crossing time
  std::vector<std::uint8_t> ccode_;  // which face (small: 2 axis + up; large: 4 axis + bits)
  std::vector<Box> box_;
  std::vector<std::uint32_t> lin_;   // linear cell of a small sphere
  std::vector<std::uint32_t> seen_;  // dedup stamp for large spheres
};

/// EventEngine::set_diameter (growth.cpp).
GrowthResult grow_sphere(particles::ParticleStore& p, std::size_t i, double diameter_m,
                         double mass_kg, const geometry::Vessel& vessel);
/// EventEngine::set_diameters (growth.cpp): one set-up for the batch.
std::vector<GrowthResult> grow_spheres(particles::ParticleStore& p,
                                       std::span<const DiameterChange> changes,
                                       const geometry::Vessel& vessel);

}  // namespace spoutdem::collisions::detail

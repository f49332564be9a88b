// The complete state of a run at a flow-step boundary: what a checkpoint stores and a resume
// restores. Everything else (cell lists, event queues, caches) is rebuilt from it, so a resumed run
// continues bit for bit. Scalars are declared once in SPOUTDEM_STATE_SCALARS; the checkpoint
// writes each as /sim/<name>.
#pragma once

#include <cstdint>

#include "spoutdem/particles/particle_store.hpp"

namespace spoutdem::sim {

// X(member, type): every scalar of the run state.
#define SPOUTDEM_STATE_SCALARS(X)                                                          \
  X(time_s, double)                       /* simulated time at the end of the last step */ \
  X(step, std::uint64_t)                  /* flow steps completed */                       \
  X(next_checkpoint_index, std::uint64_t) /* next simulated-time checkpoint k*interval */  \
  X(next_snapshot_index, std::uint64_t)   /* next snapshot k*interval */                   \
  X(next_psd_sample_index, std::uint64_t) /* next psd_samples row k*interval */            \
  X(next_growth_event_id, std::uint64_t)  /* id of the next growth event */                \
  X(wall_collisions, std::uint64_t)       /* wall events executed */                       \
  X(pair_collisions, std::uint64_t)       /* particle-particle events executed */          \
  X(overlaps_detected, std::uint64_t)     /* overlap diagnostic, must stay 0 */            \
  X(event_cap_hits, std::uint64_t)        /* steps where the per-particle event cap hit */

struct SimState {
#define SPOUTDEM_DECLARE_SCALAR(member, type) type member{};
  SPOUTDEM_STATE_SCALARS(SPOUTDEM_DECLARE_SCALAR)
#undef SPOUTDEM_DECLARE_SCALAR

  particles::ParticleStore particles;

  /// Calls f(name, member&) for every scalar, in declaration order.
  template <class F>
  void for_each_scalar(F&& f) {
#define SPOUTDEM_VISIT_SCALAR(member, type) f(#member, member);
    SPOUTDEM_STATE_SCALARS(SPOUTDEM_VISIT_SCALAR)
#undef SPOUTDEM_VISIT_SCALAR
  }
  template <class F>
  void for_each_scalar(F&& f) const {
#define SPOUTDEM_VISIT_SCALAR(member, type) f(#member, member);
    SPOUTDEM_STATE_SCALARS(SPOUTDEM_VISIT_SCALAR)
#undef SPOUTDEM_VISIT_SCALAR
  }
};

}  // namespace spoutdem::sim

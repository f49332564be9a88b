// The droplets of the spray (docs/model.md §7) and the per-nozzle bookkeeping, as struct-of-arrays
// stores declared once in X-macro lists like the particle store: the checkpoint writes every
// field as /droplets/<h5 name> and /spray/<h5 name>, so nothing of the spray's state can be
// forgotten across a restart. Units: position m, velocity m/s, times s.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "spoutdem/core/vec3.hpp"
#include "spoutdem/particles/particle_store.hpp"

namespace spoutdem::spray {

using particles::FieldInfo;

// X(member, element type, HDF5 dataset name, in snapshots)
#define SPOUTDEM_DROPLET_FIELDS(X)                    \
  X(id, std::uint64_t, "id", true)                    \
  X(nozzle, std::int32_t, "nozzle", true)             \
  X(position, ::spoutdem::Vec3, "position_m", true)   \
  X(velocity, ::spoutdem::Vec3, "velocity_m_s", true) \
  X(birth_time, double, "birth_time_s", true)

/// Airborne droplets, in injection order (ids increasing). A droplet is a point of the nozzle's
/// diameter and density: it carries no mass of its own here.
class DropletStore {
 public:
#define SPOUTDEM_DECLARE_FIELD(member, type, h5, snap) std::vector<type> member;
  SPOUTDEM_DROPLET_FIELDS(SPOUTDEM_DECLARE_FIELD)
#undef SPOUTDEM_DECLARE_FIELD

  std::size_t size() const {
    return id.size();
  }
  bool empty() const {
    return id.empty();
  }
  void resize(std::size_t n);
  bool consistent() const;
  void push_back(std::uint64_t droplet_id, std::int32_t nozzle_index, const Vec3& x, const Vec3& v,
                 double birth_time_s);
  /// Keeps the droplets with keep[i] != 0, in order.
  void compact(const std::vector<std::uint8_t>& keep);

  template <class F>
  void for_each_field(F&& f) {
#define SPOUTDEM_VISIT_FIELD(member, type, h5, snap) f(FieldInfo{h5, snap}, member);
    SPOUTDEM_DROPLET_FIELDS(SPOUTDEM_VISIT_FIELD)
#undef SPOUTDEM_VISIT_FIELD
  }
  template <class F>
  void for_each_field(F&& f) const {
#define SPOUTDEM_VISIT_FIELD(member, type, h5, snap) f(FieldInfo{h5, snap}, member);
    SPOUTDEM_DROPLET_FIELDS(SPOUTDEM_VISIT_FIELD)
#undef SPOUTDEM_VISIT_FIELD
  }
};

// X(member, element type, HDF5 dataset name, in snapshots): one row per nozzle.
#define SPOUTDEM_NOZZLE_FIELDS(X)                              \
  X(injected, std::uint64_t, "droplets_injected", false)       \
  X(merged, std::uint64_t, "droplets_merged", false)           \
  X(lost_outlet, std::uint64_t, "droplets_lost_outlet", false) \
  X(lost_wall, std::uint64_t, "droplets_lost_wall", false)     \
  X(carry, double, "injection_carry", false)

/// Per nozzle, since the start of the run: droplets injected, merged with a particle, lost
/// through the outlet, lost on a wall, and the fractional droplet not yet injected (the
/// remainder of rate × time / droplet mass, so that no droplet is lost or gained by rounding,
/// across any number of steps and restarts). Balance, exact in integers:
/// injected = merged + airborne + lost_outlet + lost_wall.
class NozzleBook {
 public:
#define SPOUTDEM_DECLARE_FIELD(member, type, h5, snap) std::vector<type> member;
  SPOUTDEM_NOZZLE_FIELDS(SPOUTDEM_DECLARE_FIELD)
#undef SPOUTDEM_DECLARE_FIELD

  std::size_t size() const {
    return injected.size();
  }
  bool empty() const {
    return injected.empty();
  }
  void resize(std::size_t n);
  bool consistent() const;

  template <class F>
  void for_each_field(F&& f) {
#define SPOUTDEM_VISIT_FIELD(member, type, h5, snap) f(FieldInfo{h5, snap}, member);
    SPOUTDEM_NOZZLE_FIELDS(SPOUTDEM_VISIT_FIELD)
#undef SPOUTDEM_VISIT_FIELD
  }
  template <class F>
  void for_each_field(F&& f) const {
#define SPOUTDEM_VISIT_FIELD(member, type, h5, snap) f(FieldInfo{h5, snap}, member);
    SPOUTDEM_NOZZLE_FIELDS(SPOUTDEM_VISIT_FIELD)
#undef SPOUTDEM_VISIT_FIELD
  }
};

}  // namespace spoutdem::spray

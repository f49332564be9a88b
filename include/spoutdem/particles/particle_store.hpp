// The particle phase as one struct-of-arrays store. Its persistent fields are declared once, in
// SPOUTDEM_PARTICLE_FIELDS; allocation, checkpoint layout (/particles/<h5 name>) and snapshots all
// iterate that list, so a new field cannot be forgotten in a checkpoint.
// Units: position m, velocity m/s, angular velocity rad/s, diameter m, mass kg, times s.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>
#include <vector>

#include "spoutdem/core/vec3.hpp"

namespace spoutdem::particles {

// X(member, element type, HDF5 dataset name, in ParaView snapshots)
#define SPOUTDEM_PARTICLE_FIELDS(X)                                      \
  X(id, std::uint64_t, "id", true)                                       \
  X(position, ::spoutdem::Vec3, "position_m", true)                      \
  X(velocity, ::spoutdem::Vec3, "velocity_m_s", true)                    \
  X(angular_velocity, ::spoutdem::Vec3, "angular_velocity_rad_s", false) \
  X(diameter, double, "diameter_m", true)                                \
  X(mass, double, "mass_kg", false)                                      \
  X(last_collision_time, double, "last_collision_time_s", false)

/// Describes one field for generic code (checkpoint, snapshot writers).
struct FieldInfo {
  std::string_view h5_name;
  bool in_snapshot;
};

class ParticleStore {
 public:
#define SPOUTDEM_DECLARE_FIELD(member, type, h5, snap) std::vector<type> member;
  SPOUTDEM_PARTICLE_FIELDS(SPOUTDEM_DECLARE_FIELD)
#undef SPOUTDEM_DECLARE_FIELD

  std::size_t size() const {
    return id.size();
  }
  bool empty() const {
    return id.empty();
  }

  /// Resizes every field (new elements value-initialised: zero).
  void resize(std::size_t n);

  /// Calls f(info, vector&) for every field, in declaration order.
  template <class F>
  void for_each_field(F&& f) {
#define SPOUTDEM_VISIT_FIELD(member, type, h5, snap) f(FieldInfo{h5, snap}, member);
    SPOUTDEM_PARTICLE_FIELDS(SPOUTDEM_VISIT_FIELD)
#undef SPOUTDEM_VISIT_FIELD
  }
  template <class F>
  void for_each_field(F&& f) const {
#define SPOUTDEM_VISIT_FIELD(member, type, h5, snap) f(FieldInfo{h5, snap}, member);
    SPOUTDEM_PARTICLE_FIELDS(SPOUTDEM_VISIT_FIELD)
#undef SPOUTDEM_VISIT_FIELD
  }

  /// Total kinetic energy, translational plus rotational with I = (2/5) m R^2 (J).
  double kinetic_energy() const;

  /// True if every field has the same length (programmer-error check).
  bool consistent() const;
};

/// Resizes every field of an X-macro store (new elements value-initialised: zero).
template <class Store>
void resize_fields(Store& s, std::size_t n) {
  s.for_each_field([n](const FieldInfo&, auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    if constexpr (std::is_same_v<T, Vec3>)
      v.resize(n, Vec3::Zero());
    else
      v.resize(n, T{});
  });
}

/// True if every field of an X-macro store has the store's size.
template <class Store>
bool fields_consistent(const Store& s) {
  bool ok = true;
  s.for_each_field([&](const FieldInfo&, const auto& v) { ok = ok && v.size() == s.size(); });
  return ok;
}

/// Mass of a sphere of diameter d (m) and density rho (kg/m^3).
double sphere_mass(double diameter_m, double density_kg_m3);

}  // namespace spoutdem::particles

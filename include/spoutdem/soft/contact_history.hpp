// The soft-sphere contacts' tangential springs as a struct-of-arrays store, declared once in an
// X-macro list like the particle store: the checkpoint writes every field as /contacts/<h5 name>,
// so a resumed soft-sphere run continues with the springs it had (docs/soft-sphere.md §3).
// Units: spring m.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "spoutdem/core/vec3.hpp"
#include "spoutdem/particles/particle_store.hpp"

namespace spoutdem::soft {

// X(member, element type, HDF5 dataset name, in snapshots)
#define SPOUTDEM_CONTACT_FIELDS(X)      \
  X(id_a, std::uint64_t, "id_a", false) \
  X(id_b, std::uint64_t, "id_b", false) \
  X(spring, ::spoutdem::Vec3, "spring_m", false)

/// The tangential springs of the contacts. Row k: the contact of particle id_a[k] with particle
/// id_b[k] (id_a < id_b), or with wall kWallId + (2 axis + side) (side 1: the wall at
/// x_axis = L); spring[k] is the tangential displacement of a's contact point relative to b's
/// (m), in the contact plane. Contacts with a zero spring are left out (a missing row is a zero
/// spring). Rows in the order of a's store index, then of b's.
class ContactHistory {
 public:
  static constexpr std::uint64_t kWallId = std::numeric_limits<std::uint64_t>::max() - 7;

#define SPOUTDEM_DECLARE_FIELD(member, type, h5, snap) std::vector<type> member;
  SPOUTDEM_CONTACT_FIELDS(SPOUTDEM_DECLARE_FIELD)
#undef SPOUTDEM_DECLARE_FIELD

  std::size_t size() const {
    return id_a.size();
  }
  bool empty() const {
    return id_a.empty();
  }
  void clear() {
    id_a.clear();
    id_b.clear();
    spring.clear();
  }
  void push_back(std::uint64_t a, std::uint64_t b, const Vec3& s) {
    id_a.push_back(a);
    id_b.push_back(b);
    spring.push_back(s);
  }
  void resize(std::size_t n) {
    id_a.resize(n);
    id_b.resize(n);
    spring.resize(n);
  }
  bool consistent() const {
    return id_b.size() == id_a.size() && spring.size() == id_a.size();
  }

  template <class F>
  void for_each_field(F&& f) {
#define SPOUTDEM_VISIT_FIELD(member, type, h5, snap) f(particles::FieldInfo{h5, snap}, member);
    SPOUTDEM_CONTACT_FIELDS(SPOUTDEM_VISIT_FIELD)
#undef SPOUTDEM_VISIT_FIELD
  }
  template <class F>
  void for_each_field(F&& f) const {
#define SPOUTDEM_VISIT_FIELD(member, type, h5, snap) f(particles::FieldInfo{h5, snap}, member);
    SPOUTDEM_CONTACT_FIELDS(SPOUTDEM_VISIT_FIELD)
#undef SPOUTDEM_VISIT_FIELD
  }
};

}  // namespace spoutdem::soft

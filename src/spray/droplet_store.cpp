#include "spoutdem/spray/droplet_store.hpp"

#include <type_traits>

#include "spoutdem/core/error.hpp"

namespace spoutdem::spray {

namespace {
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
template <class Store>
bool fields_consistent(const Store& s) {
  bool ok = true;
  s.for_each_field([&](const FieldInfo&, const auto& v) { ok = ok && v.size() == s.size(); });
  return ok;
}
}  // namespace

void DropletStore::resize(std::size_t n) { resize_fields(*this, n); }
bool DropletStore::consistent() const { return fields_consistent(*this); }
void NozzleBook::resize(std::size_t n) { resize_fields(*this, n); }
bool NozzleBook::consistent() const { return fields_consistent(*this); }

void DropletStore::push_back(std::uint64_t droplet_id, std::int32_t nozzle_index, const Vec3& x,
                             const Vec3& v, double birth_time_s) {
  id.push_back(droplet_id);
  nozzle.push_back(nozzle_index);
  position.push_back(x);
  velocity.push_back(v);
  birth_time.push_back(birth_time_s);
}

void DropletStore::compact(const std::vector<std::uint8_t>& keep) {
  SPOUTDEM_ASSERT(keep.size() == size(), "compact: mask of another length");
  for_each_field([&](const FieldInfo&, auto& v) {
    std::size_t out = 0;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (keep[i]) v[out++] = v[i];
    v.resize(out);
  });
}

}  // namespace spoutdem::spray

#include "spoutdem/spray/droplet_store.hpp"

#include "spoutdem/core/error.hpp"

namespace spoutdem::spray {

void DropletStore::resize(std::size_t n) {
  particles::resize_fields(*this, n);
}
bool DropletStore::consistent() const {
  return particles::fields_consistent(*this);
}
void NozzleBook::resize(std::size_t n) {
  particles::resize_fields(*this, n);
}
bool NozzleBook::consistent() const {
  return particles::fields_consistent(*this);
}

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

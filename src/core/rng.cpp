#include "spoutdem/core/rng.hpp"

#include <cmath>
#include <numbers>

namespace spoutdem {
namespace {
constexpr std::uint32_t kM0 = 0xD2511F53u;
constexpr std::uint32_t kM1 = 0xCD9E8D57u;
constexpr std::uint32_t kW0 = 0x9E3779B9u;
constexpr std::uint32_t kW1 = 0xBB67AE85u;

inline void mulhilo(std::uint32_t a, std::uint32_t b, std::uint32_t& hi, std::uint32_t& lo) {
  const std::uint64_t p = static_cast<std::uint64_t>(a) * b;
  hi = static_cast<std::uint32_t>(p >> 32);
  lo = static_cast<std::uint32_t>(p);
}
}  // namespace

PhiloxBlock philox4x32_10(PhiloxBlock c, std::array<std::uint32_t, 2> k) {
  for (int round = 0; round < 10; ++round) {
    std::uint32_t hi0, lo0, hi1, lo1;
    mulhilo(kM0, c[0], hi0, lo0);
    mulhilo(kM1, c[2], hi1, lo1);
    c = {hi1 ^ c[1] ^ k[0], lo1, hi0 ^ c[3] ^ k[1], lo0};
    k[0] += kW0;
    k[1] += kW1;
  }
  return c;
}

std::uint64_t CounterRng::bits64() {
  const std::uint64_t block = index_ / 2;
  const bool upper = (index_ % 2) != 0;
  ++index_;
  const PhiloxBlock ctr = {stream_, static_cast<std::uint32_t>(entity_),
                           static_cast<std::uint32_t>(entity_ >> 32),
                           static_cast<std::uint32_t>(block)};
  // The block index beyond 2^32 draws per entity is folded into the key's upper word; no caller
  // comes near that many draws for one entity.
  const std::array<std::uint32_t, 2> key = {
      static_cast<std::uint32_t>(seed_),
      static_cast<std::uint32_t>(seed_ >> 32) ^ static_cast<std::uint32_t>(block >> 32)};
  const PhiloxBlock r = philox4x32_10(ctr, key);
  return upper ? (static_cast<std::uint64_t>(r[2]) << 32 | r[3])
               : (static_cast<std::uint64_t>(r[0]) << 32 | r[1]);
}

double CounterRng::uniform() {
  return static_cast<double>(bits64() >> 11) * 0x1.0p-53;
}

double CounterRng::normal() {
  const double u1 = uniform_open0();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace spoutdem

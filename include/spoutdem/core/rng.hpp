// Counter-based random numbers: Philox4x32-10 (Salmon et al., "Parallel random numbers: as easy as
// 1, 2, 3", SC'11). A draw is a pure function of (seed, stream, entity, counter): nothing is
// order-dependent, nothing needs to be checkpointed, and a restart reproduces every number.
#pragma once

#include <array>
#include <cstdint>

namespace spoutdem {

/// Streams: one per purpose, so that adding a draw in one place never shifts another.
enum class RngStream : std::uint32_t {
  psd = 1,        ///< particle size sampling, entity = particle index
  insertion = 2,  ///< insertion jitter, entity = particle index
  mixture = 3,    ///< mixture permutation, entity = swap index
  spray = 4,      ///< droplet injection, entity = droplet id
  test = 99,      ///< tests only
};

using PhiloxBlock = std::array<std::uint32_t, 4>;

/// One Philox4x32-10 block: 4 x 32 random bits from a 128-bit counter and a 64-bit key.
PhiloxBlock philox4x32_10(PhiloxBlock counter, std::array<std::uint32_t, 2> key);

/// A cheap handle over one (seed, stream, entity) sequence; draw k is block k/2 of the counter
/// (stream, entity_lo, entity_hi, k/2), half k%2. Copyable, no hidden state beyond the index.
class CounterRng {
 public:
  CounterRng(std::uint64_t seed, RngStream stream, std::uint64_t entity)
      : seed_(seed), stream_(static_cast<std::uint32_t>(stream)), entity_(entity) {}

  /// Uniform double in [0, 1) with 53 random bits; advances by one draw.
  double uniform();
  /// Uniform double in (0, 1]; safe for log().
  double uniform_open0() { return 1.0 - uniform(); }
  /// Standard normal by Box–Muller (two uniform draws).
  double normal();
  std::uint64_t bits64();
  std::uint64_t draws() const { return index_; }

 private:
  std::uint64_t seed_;
  std::uint32_t stream_;
  std::uint64_t entity_;
  std::uint64_t index_ = 0;
};

}  // namespace spoutdem

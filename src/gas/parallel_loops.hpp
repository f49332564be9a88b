// The gas solver's loops over the threads of numerics.threads (internal to gas; translation units
// compiled with OpenMP). A loop's index range is cut into the threads' fixed chunks
// (core/parallel.hpp); element-wise loops give the same bits for any partition, and reductions
// combine per-chunk partials in chunk order, so a result depends on the thread count only. Loops
// over little work run on the calling thread, over the same chunks: a fork would cost more than
// they take, and the bits do not change.
#pragma once

#include <cstddef>

#include "spoutdem/core/parallel.hpp"

namespace spoutdem::gas::detail {

using parallel::Range;

/// Below this many points a loop stays on the calling thread (a fork and join of the team costs a
/// few microseconds, about as long as 2000 simple point updates).
inline constexpr std::size_t kMinParallelWork = 2048;

/// Calls f(range) for the chunks of [0, n) on `threads` threads; work: the points the whole loop
/// touches. Only for element-wise loops (no chunk reads what another writes): a small loop runs
/// as the single range [0, n).
template <class F>
void for_ranges(int threads, std::size_t n, std::size_t work, F&& f) {
  if (threads <= 1 || work < kMinParallelWork) {
    f(Range{0, n});
    return;
  }
  parallel::for_chunks(threads, [&](int c) { f(parallel::chunk(n, c, threads)); });
}

/// combine(... combine(f(chunk 0), f(chunk 1)) ..., f(chunk threads - 1)): the chunks of [0, n)
/// computed on their own threads (on the calling thread when the work is small: same bits), the
/// partials combined in chunk order. With one thread f({0, n}).
template <class T, class F, class Combine>
T reduce_ranges(int threads, std::size_t n, std::size_t work, F&& f, Combine&& combine) {
  if (threads <= 1) return f(Range{0, n});
  if (work < kMinParallelWork) {
    T acc = f(parallel::chunk(n, 0, threads));
    for (int c = 1; c < threads; ++c) acc = combine(acc, f(parallel::chunk(n, c, threads)));
    return acc;
  }
  return parallel::reduce_chunks<T>(threads, n, f, combine);
}

/// The sum of f(range) over the chunks, added in chunk order (a deterministic dot product).
template <class F>
double sum_ranges(int threads, std::size_t n, std::size_t work, F&& f) {
  return reduce_ranges<double>(threads, n, work, f, [](double a, double b) { return a + b; });
}

}  // namespace spoutdem::gas::detail

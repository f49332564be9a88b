// Deterministic parallel loops over OpenMP (numerics.threads). Work is cut into `chunks` contiguous
// index ranges fixed by the configured thread count, never by the runtime's team size or timing,
// and anything summed across chunks is combined in chunk order by the caller: the same build,
// manifest and thread count give the same bits (docs/service.md, "Resume and determinism"),
// whatever the scheduling. Include only from translation units compiled with OpenMP (the module
// links OpenMP::OpenMP_CXX privately); with chunks = 1 it is a plain loop.
#pragma once

#include <cstddef>
#include <vector>

namespace spoutdem::parallel {

struct Range {
  std::size_t begin, end;
};

/// Chunk c of `chunks` equal contiguous parts of [0, n).
inline Range chunk(std::size_t n, int c, int chunks) {
  const auto k = static_cast<std::size_t>(chunks);
  const auto i = static_cast<std::size_t>(c);
  return {n * i / k, n * (i + 1) / k};
}

/// Calls f(c) for c in [0, chunks), one chunk per thread.
template <class F>
void for_chunks(int chunks, F&& f) {
  if (chunks <= 1) {
    f(0);
    return;
  }
#pragma omp parallel for schedule(static, 1) num_threads(chunks)
  for (int c = 0; c < chunks; ++c) f(c);
}

/// Calls f(i) for every i in [0, n), chunk by chunk (f must not throw).
template <class F>
void for_each_index(int chunks, std::size_t n, F&& f) {
  for_chunks(chunks, [&](int c) {
    const Range r = chunk(n, c, chunks);
    for (std::size_t i = r.begin; i < r.end; ++i) f(i);
  });
}

/// Combines f(chunk(n, c, chunks)) over c in [0, chunks): each chunk's value is computed on its own
/// thread, then the values are combined in chunk order, result = combine(... combine(v_0, v_1) ...,
/// v_{chunks-1}). The bits depend on n and chunks only (never on `#pragma omp reduction`, whose
/// order is unspecified); with chunks = 1 it is f({0, n}). T must be default-constructible.
template <class T, class F, class Combine>
T reduce_chunks(int chunks, std::size_t n, F&& f, Combine&& combine) {
  if (chunks <= 1) return f(Range{0, n});
  std::vector<T> part(static_cast<std::size_t>(chunks));
  for_chunks(chunks, [&](int c) { part[static_cast<std::size_t>(c)] = f(chunk(n, c, chunks)); });
  T acc = part[0];
  for (std::size_t c = 1; c < part.size(); ++c) acc = combine(acc, part[c]);
  return acc;
}

}  // namespace spoutdem::parallel

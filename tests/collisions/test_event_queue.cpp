// The four event queues against a linear scan: after every re-key the top is the lexicographic
// minimum of (time, index) over all entries (ties to the lower index), for sizes that fill the
// 4-ary tournament tree's leaves exactly, leave most of them empty, or are a single entry.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <vector>

#include "spoutdem/collisions/event_queue.hpp"
#include "spoutdem/core/rng.hpp"

using namespace spoutdem;
using namespace spoutdem::collisions;

namespace {

template <class Queue>
void check_against_scan(std::uint32_t n, std::uint64_t seed) {
  Queue q;
  q.reset(n);
  std::vector<double> t(n, std::numeric_limits<double>::infinity());
  for (std::uint64_t step = 0; step < 20 * n + 50; ++step) {
    CounterRng r(seed, RngStream::test, step);
    const auto i = static_cast<std::uint32_t>(r.uniform() * n) % n;
    // Coarse times (multiples of 1/8) so that ties are frequent; sometimes "never".
    const double u = r.uniform();
    t[i] = u < 0.1 ? std::numeric_limits<double>::infinity() : static_cast<int>(u * 64) / 8.0;
    q.set(i, t[i]);
    std::uint32_t best = 0;
    for (std::uint32_t k = 1; k < n; ++k)
      if (t[k] < t[best]) best = k;
    ASSERT_EQ(q.top_time(), t[best]) << "n " << n << " step " << step;
    if (t[best] < std::numeric_limits<double>::infinity()) {
      ASSERT_EQ(q.top(), best) << "n " << n << " step " << step;
    }
  }
}

}  // namespace

TEST(EventQueue, TournamentTreeTopIsTheMinimumWithTiesToTheLowerIndex) {
  for (std::uint32_t n : {1u, 3u, 4u, 5u, 16u, 17u, 64u, 1000u})
    check_against_scan<TournamentTree>(n, n);
}

TEST(EventQueue, IndexedHeapTopIsTheMinimumWithTiesToTheLowerIndex) {
  for (std::uint32_t n : {1u, 3u, 5u, 17u, 1000u}) check_against_scan<IndexedHeap>(n, n + 7);
}

TEST(EventQueue, LazyHeapTopIsTheMinimumWithTiesToTheLowerIndex) {
  for (std::uint32_t n : {1u, 3u, 5u, 17u, 1000u}) check_against_scan<LazyHeap>(n, n + 11);
}

TEST(EventQueue, CalendarTopIsTheMinimumWithTiesToTheLowerIndex) {
  // reset() leaves the horizon at [0, 1): the keys up to 7.875 pass through the overflow bucket
  // and its re-spreading again and again.
  for (std::uint32_t n : {1u, 2u, 3u, 5u, 17u, 1000u}) check_against_scan<CalendarQueue>(n, n + 13);
}

namespace {

// As the engine uses the calendar: build() from every sphere's key in [0, 1) (one of `levels`
// values, or never), then pop the top and re-key it later (or never) until nothing is left before
// the end, against the tournament tree.
void pop_against_tree(std::uint32_t n, int levels) {
  std::vector<double> key(n);
  std::vector<std::uint32_t> rank(n);
  for (std::uint32_t k = 0; k < n; ++k) {
    CounterRng r(5, RngStream::test, k);
    key[k] = r.uniform() < 0.05
                 ? std::numeric_limits<double>::infinity()
                 : static_cast<int>(r.uniform() * levels) / static_cast<double>(levels);
    rank[k] = n - 1 - k;  // ties go to the lower rank, not the lower index
  }
  CalendarQueue c;
  TournamentTree t;
  c.build(n, rank.data(), [&](std::uint32_t k) { return key[k]; });
  t.build(n, rank.data(), [&](std::uint32_t k) { return key[k]; });
  for (std::uint64_t step = 0;; ++step) {
    ASSERT_EQ(c.top_time(), t.top_time()) << "n " << n << " step " << step;
    if (!(t.top_time() < 1.0)) break;
    ASSERT_EQ(c.top(), t.top()) << "n " << n << " step " << step;
    const std::uint32_t i = t.top();
    CounterRng r(6, RngStream::test, step);
    const double u = r.uniform();
    // Later by up to 0.1 (ties frequent), beyond the horizon, or never.
    const double next = u < 0.1    ? std::numeric_limits<double>::infinity()
                        : u < 0.15 ? t.top_time() + 2.0
                                   : t.top_time() + static_cast<int>(u * 26) / 256.0;
    c.set(i, next);
    t.set(i, next);
    ASSERT_LT(step, 100u * n + 100u);
  }
}

}  // namespace

TEST(EventQueue, CalendarBuiltFromKeysAgreesWithTheTreeThroughAFlowStep) {
  for (std::uint32_t n : {1u, 7u, 500u}) pop_against_tree(n, 256);
}

TEST(EventQueue, CalendarBucketsFullerThanALineChainAndEmptyAgain) {
  // 4000 keys on 16 values: ~240 keys share a bucket (a line holds 14), so buckets chain lines
  // from the pool, which return to it when the calendar passes them and are taken again by the
  // re-keys; a tenth of the keys wait beyond the horizon (its 90th percentile) and are re-spread.
  pop_against_tree(4000, 16);
}

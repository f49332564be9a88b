// Scheduling for the event-driven engine: a priority queue over per-particle minima. Each
// particle holds only its earliest predicted event (event_engine.hpp); the queue orders entries
// by the key (time, rank), the rank given at reset (the engine passes each sphere's store index,
// so that its tie-breaks do not depend on its internal order), and nothing depends on pointer
// values or insertion order. Invalidation is cheap: a stale event is detected by the partner's
// event counter when it reaches the top, and the particle is re-predicted then.
//
// Four interchangeable queues with the same interface (reset / build / set / top / top_time;
// build(n, rank, key) is reset(n, rank) followed by set(k, key(k)) for every k):
//  - TournamentTree: complete binary tree of (time, rank) winners; set() walks leaf to root and
//    stops as soon as a node is unchanged; build() fills the leaves and then every node bottom-up
//    in one sequential pass (a flow step starts with every sphere keyed). No allocation in the
//    loop. (A 4-ary tree, four
//    siblings per cache line, measured level with it on the phi = 0.3 gas of 1e5 spheres.)
//  - IndexedHeap: binary min-heap with a position index (decrease/increase key in place).
//  - LazyHeap: std::push_heap of (time, index, stamp); a re-keyed particle leaves its old entry
//    behind, dropped when it surfaces (the textbook "binary heap with lazy deletion").
//  - CalendarQueue: time buckets in front of a small indexed heap (Paul 2007), see below.
// The calendar is the queue the engine runs (EngineParams::queue; no manifest key chooses
// another). The other three are reference implementations: only the tests
// (EventEngine.QueuesAgreeBitForBit, the same bits with every queue) and the benchmarks
// (bench_collisions, BM_Queue*) use them.
// Measured by bench_collisions (BM_Queue*, elastic gas of 1e5 spheres at packing fraction 0.3,
// one core, GCC 12 -O3): tournament tree 167 k, indexed heap 172 k (level, within noise), lazy
// heap 153 k collisions/s; the queue is a small share of the cost (predictions dominate).
// Since the other costs fell (issue 10) the queue took 13-25 % of a dense bed's time, most of it
// cache misses on the tree's lower levels: the calendar, which touches one bucket and a heap of
// a few entries per re-key, is the default (EngineParams::queue). Measured against the tree
// alternating in one session: BM_SettlingBed 1013 / 1043 / 933 k against 944 / 944 / 840 k
// collisions/s (+8 %), BM_PeerCase/29/300 214 / 217 / 236 k against 185 / 200 / 228 k (+7 %),
// BM_PeerCase/29/500 403 / 412 k against 391 / 392 k (+4 %). Its buckets were std::vectors until
// they became one cache line each with a horizon up to the keys' 90th percentile (see the class)
// and the engine prefetches the likeliest next top (upcoming()): against that build, alternating,
// 3 repeats (min / median, k collisions/s) BM_PeerCase/29/300 417 / 477 → 426 / 505 (+6 %),
// /29/500 801 / 837 → 796 / 944 (+13 %), level at N 1e4 and on BM_SettlingBed and the Yue bed.
// Every queue gives the same bits.
// Times in s.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace spoutdem::collisions {

enum class QueueKind { tournament_tree, indexed_heap, lazy_heap, calendar };

namespace detail {
struct Key {
  double t;
  std::uint32_t i;     // the entry (the engine's internal sphere index)
  std::uint32_t rank;  // its tie-break key (the sphere's store index)
};
inline bool before(const Key& a, const Key& b) {
  return a.t < b.t || (a.t == b.t && a.rank < b.rank);
}
inline std::uint32_t rank_of(const std::uint32_t* rank, std::size_t k) {
  return rank != nullptr ? rank[k] : static_cast<std::uint32_t>(k);
}

// A binary min-heap of keys, shared by IndexedHeap and CalendarQueue: place(p, key) stores key
// in slot p and records the slot where the queue keeps its entries' positions.
template <class Place>
void heap_up(std::vector<Key>& heap, std::size_t p, Place&& place) {
  const Key k = heap[p];
  while (p > 0) {
    const std::size_t q = (p - 1) / 2;
    if (!before(k, heap[q])) break;
    place(p, heap[q]);
    p = q;
  }
  place(p, k);
}
template <class Place>
void heap_down(std::vector<Key>& heap, std::size_t p, Place&& place) {
  const Key k = heap[p];
  const std::size_t n = heap.size();
  for (;;) {
    std::size_t c = 2 * p + 1;
    if (c >= n) break;
    if (c + 1 < n && before(heap[c + 1], heap[c])) ++c;
    if (!before(heap[c], k)) break;
    place(p, heap[c]);
    p = c;
  }
  place(p, k);
}
}  // namespace detail

class TournamentTree {
 public:
  void reset(std::size_t n, const std::uint32_t* rank = nullptr) {
    leaves_ = 1;
    while (leaves_ < n) leaves_ <<= 1;
    node_.assign(2 * leaves_, detail::Key{std::numeric_limits<double>::infinity(), 0, 0});
    for (std::size_t k = 0; k < leaves_; ++k) {
      node_[leaves_ + k].i = static_cast<std::uint32_t>(k);
      node_[leaves_ + k].rank = k < n ? detail::rank_of(rank, k) : static_cast<std::uint32_t>(k);
    }
    for (std::size_t p = leaves_ - 1; p >= 1; --p)
      node_[p] = detail::before(node_[2 * p], node_[2 * p + 1]) ? node_[2 * p] : node_[2 * p + 1];
  }
  /// reset() and set(k, key(k)) for every k < n, in one bottom-up pass (O(n), sequential).
  template <class KeyOf>
  void build(std::size_t n, const std::uint32_t* rank, KeyOf&& key) {
    leaves_ = 1;
    while (leaves_ < n) leaves_ <<= 1;
    node_.resize(2 * leaves_);
    for (std::size_t k = 0; k < leaves_; ++k)
      node_[leaves_ + k] =
          k < n ? detail::Key{key(static_cast<std::uint32_t>(k)), static_cast<std::uint32_t>(k),
                              detail::rank_of(rank, k)}
                : detail::Key{std::numeric_limits<double>::infinity(),
                              static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(k)};
    for (std::size_t p = leaves_ - 1; p >= 1; --p)
      node_[p] = detail::before(node_[2 * p], node_[2 * p + 1]) ? node_[2 * p] : node_[2 * p + 1];
  }
  void set(std::uint32_t i, double t) {
    std::size_t p = leaves_ + i;
    node_[p].t = t;
    while (p > 1) {
      const detail::Key& a = node_[p];
      const detail::Key& b = node_[p ^ 1];
      const detail::Key& w = detail::before(a, b) ? a : b;
      p >>= 1;
      if (node_[p].t == w.t && node_[p].i == w.i) break;
      node_[p] = w;
    }
  }
  std::uint32_t top() const { return node_[1].i; }
  double top_time() const { return node_[1].t; }

 private:
  std::size_t leaves_ = 1;
  std::vector<detail::Key> node_;  // node_[1] is the root; leaves at [leaves_, 2 leaves_)
};

class IndexedHeap {
 public:
  void reset(std::size_t n, const std::uint32_t* rank = nullptr) {
    heap_.resize(n);
    pos_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      heap_[k] = {std::numeric_limits<double>::infinity(), static_cast<std::uint32_t>(k),
                  detail::rank_of(rank, k)};
      pos_[k] = static_cast<std::uint32_t>(k);
    }
  }
  template <class KeyOf>
  void build(std::size_t n, const std::uint32_t* rank, KeyOf&& key) {
    reset(n, rank);
    for (std::size_t k = 0; k < n; ++k)
      set(static_cast<std::uint32_t>(k), key(static_cast<std::uint32_t>(k)));
  }
  void set(std::uint32_t i, double t) {
    std::size_t p = pos_[i];
    const double old = heap_[p].t;
    heap_[p].t = t;
    if (t < old) {
      up(p);
    } else {
      down(p);
    }
  }
  std::uint32_t top() const { return heap_[0].i; }
  double top_time() const { return heap_[0].t; }

 private:
  void place(std::size_t p, const detail::Key& k) {
    heap_[p] = k;
    pos_[k.i] = static_cast<std::uint32_t>(p);
  }
  void up(std::size_t p) {
    detail::heap_up(heap_, p, [this](std::size_t q, const detail::Key& k) { place(q, k); });
  }
  void down(std::size_t p) {
    detail::heap_down(heap_, p, [this](std::size_t q, const detail::Key& k) { place(q, k); });
  }
  std::vector<detail::Key> heap_;
  std::vector<std::uint32_t> pos_;
};

class LazyHeap {
 public:
  void reset(std::size_t n, const std::uint32_t* rank = nullptr) {
    heap_.clear();
    stamp_.assign(n, 0);
    rank_.resize(n);
    for (std::size_t k = 0; k < n; ++k) rank_[k] = detail::rank_of(rank, k);
    time_.assign(n, std::numeric_limits<double>::infinity());
  }
  template <class KeyOf>
  void build(std::size_t n, const std::uint32_t* rank, KeyOf&& key) {
    reset(n, rank);
    for (std::size_t k = 0; k < n; ++k)
      set(static_cast<std::uint32_t>(k), key(static_cast<std::uint32_t>(k)));
  }
  void set(std::uint32_t i, double t) {
    ++stamp_[i];
    time_[i] = t;
    if (t == std::numeric_limits<double>::infinity()) return;
    heap_.push_back({t, i, stamp_[i], rank_[i]});
    std::push_heap(heap_.begin(), heap_.end(), later);
    if (heap_.size() > 4 * stamp_.size() + 64) compact();
  }
  std::uint32_t top() {
    clean();
    return heap_.empty() ? 0 : heap_.front().i;
  }
  double top_time() {
    clean();
    return heap_.empty() ? std::numeric_limits<double>::infinity() : heap_.front().t;
  }

 private:
  struct Entry {
    double t;
    std::uint32_t i;
    std::uint32_t stamp;
    std::uint32_t rank;
  };
  static bool later(const Entry& a, const Entry& b) {
    return a.t > b.t || (a.t == b.t && a.rank > b.rank);
  }
  void clean() {
    while (!heap_.empty() && heap_.front().stamp != stamp_[heap_.front().i]) {
      std::pop_heap(heap_.begin(), heap_.end(), later);
      heap_.pop_back();
    }
  }
  void compact() {
    std::erase_if(heap_, [&](const Entry& e) { return e.stamp != stamp_[e.i]; });
    std::make_heap(heap_.begin(), heap_.end(), later);
  }
  std::vector<Entry> heap_;
  std::vector<std::uint32_t> stamp_, rank_;
  std::vector<double> time_;
};

/// A calendar of time buckets in front of a small indexed heap (after Paul's event calendar,
/// J. Comput. Phys. 221 (2007) 615, as Smallenburg's EDMD uses it): the bucket of a key is
/// floor((t − lo) / w) over a horizon [lo, hi) of B buckets (B ≈ n / 2; at build() and at each
/// re-spread the horizon runs from the earliest key to the 90th percentile, see horizon(); keys
/// beyond it wait in an overflow list, re-spread when the calendar reaches it). Only the keys of
/// the current bucket and earlier sit in the heap, ordered by (time, rank); a later bucket is an
/// unsorted set, entered and left in O(1). Because the bucket index is a non-decreasing function of
/// t, every key in a later bucket is strictly later than every key in the heap: the heap's top is
/// the global minimum, ties to the lower rank, exactly as the other queues (nothing depends on the
/// order within a bucket).
///
/// Memory: in a large bed consecutive re-keys are scattered, so a re-key costs a cache miss per
/// line it touches. A bucket is one 64-byte line holding its count and up to 14 entry indices
/// (a full first line moves behind a fresh one from a pool, so an insert writes one line; the
/// chained lines return to the pool when the calendar passes the bucket), and an
/// entry's key, rank and place (bucket, heap slot or overflow slot) are one 16-byte record:
/// a re-key reads the entry's record, its old bucket's line and its new bucket's line. (The
/// calendar before kept a std::vector per bucket: header, storage and the moved entry's slot,
/// twice, and three per-entry arrays.) Times and ranks of a bucket's entries are read from their
/// records when the calendar reaches it.
class CalendarQueue {
 public:
  void reset(std::size_t n, const std::uint32_t* rank = nullptr) {
    rec_.resize(n);
    for (std::size_t k = 0; k < n; ++k)
      rec_[k] = Rec{std::numeric_limits<double>::infinity(), detail::rank_of(rank, k), kNone};
    heap_.clear();
    over_.clear();
    nb_ = std::max<std::size_t>(1, n / 2);
    line_.assign(nb_, Line{});
    free_ = 0;
    lo_ = 0.0;
    inv_w_ = static_cast<double>(nb_);  // horizon [0, 1) until build() or a re-spread
    cur_ = 0;
  }
  template <class KeyOf>
  void build(std::size_t n, const std::uint32_t* rank, KeyOf&& key) {
    reset(n, rank);
    times_.clear();
    for (std::size_t k = 0; k < n; ++k) {
      rec_[k].t = key(static_cast<std::uint32_t>(k));
      if (rec_[k].t < std::numeric_limits<double>::infinity()) times_.push_back(rec_[k].t);
    }
    horizon();
    for (std::size_t k = 0; k < n; ++k) insert(static_cast<std::uint32_t>(k), rec_[k].t);
  }
  void set(std::uint32_t i, double t) {
    remove(i);
    insert(i, t);
  }
  std::uint32_t top() {
    settle();
    return heap_.empty() ? 0 : heap_.front().i;
  }
  double top_time() {
    settle();
    return heap_.empty() ? std::numeric_limits<double>::infinity() : heap_.front().t;
  }
  /// Calls f(i) for the entries likeliest to be the next top after the current one (the heap's
  /// second level), for prefetching: a hint, nothing more.
  template <class F>
  void upcoming(F&& f) const {
    for (std::size_t p = 1; p < 3 && p < heap_.size(); ++p) f(heap_[p].i);
  }

 private:
  static constexpr std::uint32_t kNone = 0xffffffffu;     // no key (never)
  static constexpr std::uint32_t kHeapBit = 0x80000000u;  // | heap slot
  static constexpr std::uint32_t kOverBit = 0x40000000u;  // | overflow slot
  static constexpr std::uint32_t kSlot = 0x3fffffffu;
  static constexpr std::uint32_t kPerLine = 14;

  struct Rec {
    double t;
    std::uint32_t rank;
    std::uint32_t where;  // a bucket (< nb_), kHeapBit | slot, kOverBit | slot, or kNone
  };
  static_assert(sizeof(Rec) == 16);
  struct alignas(64) Line {
    std::uint32_t count = 0;
    std::uint32_t next = 0;  // the bucket's next line in line_ (0: none; line 0 is a bucket)
    std::uint32_t item[kPerLine] = {};
  };
  static_assert(sizeof(Line) == 64);

  /// A horizon for the finite keys in times_ (reordered): from the earliest to the 90th
  /// percentile of them (to the latest if that is no later than the earliest). The keys of a flow
  /// step are dense near its start and thin out (each sphere's next event, ~exponential, and a tail
  /// of slow spheres): spread up to the latest, the front buckets would hold tens of keys each,
  /// spread up to the 90th percentile they hold a few and a tenth of the keys overflow.
  void horizon() {
    cur_ = 0;
    if (times_.empty()) return;
    const auto [lo, hi] = std::minmax_element(times_.begin(), times_.end());
    lo_ = *lo;
    double span = *hi - lo_;
    auto q = times_.begin() + static_cast<std::ptrdiff_t>((9 * (times_.size() - 1)) / 10);
    std::nth_element(times_.begin(), q, times_.end());
    if (*q > lo_) span = *q - lo_;
    inv_w_ =
        span > 0.0 ? static_cast<double>(nb_) / (span * (1.0 + 1e-9)) : static_cast<double>(nb_);
  }
  std::size_t index(double t) const {
    const double x = (t - lo_) * inv_w_;
    if (!(x >= 0.0)) return 0;
    if (x >= static_cast<double>(nb_)) return nb_;  // overflow
    return static_cast<std::size_t>(x);
  }
  void insert(std::uint32_t i, double t) {
    Rec& r = rec_[i];
    r.t = t;
    if (!(t < std::numeric_limits<double>::infinity())) {
      r.where = kNone;
      return;
    }
    const std::size_t b = index(t);
    if (b <= cur_) {
      heap_.push_back({t, i, r.rank});
      up(heap_.size() - 1);
      return;
    }
    if (b == nb_) {
      r.where = kOverBit | static_cast<std::uint32_t>(over_.size());
      over_.push_back(i);
      return;
    }
    r.where = static_cast<std::uint32_t>(b);
    if (line_[b].count == kPerLine) {
      // A full first line moves behind a fresh one: an insert touches one line.
      const std::uint32_t fresh = take_line();
      line_[fresh] = line_[b];
      line_[b].count = 0;
      line_[b].next = fresh;
    }
    Line& line = line_[b];
    line.item[line.count++] = i;
  }
  void remove(std::uint32_t i) {
    Rec& r = rec_[i];
    const std::uint32_t w = r.where;
    if (w == kNone) return;
    r.where = kNone;
    if (w & kHeapBit) {
      const std::size_t s = w & kSlot;
      const detail::Key last = heap_.back();
      heap_.pop_back();
      if (s < heap_.size()) {
        const detail::Key old = heap_[s];
        place(s, last);
        if (detail::before(last, old)) {
          up(s);
        } else {
          down(s);
        }
      }
      return;
    }
    if (w & kOverBit) {
      const std::size_t s = w & kSlot;
      const std::uint32_t last = over_.back();
      over_.pop_back();
      if (s < over_.size()) {
        over_[s] = last;
        rec_[last].where = kOverBit | static_cast<std::uint32_t>(s);
      }
      return;
    }
    // A bucket: i is in one of its lines (a line emptied in the middle of the chain stays
    // chained; insert fills it first).
    for (std::uint32_t l = w;; l = line_[l].next) {
      Line& line = line_[l];
      for (std::uint32_t a = 0; a < line.count; ++a)
        if (line.item[a] == i) {
          line.item[a] = line.item[--line.count];
          return;
        }
    }
  }
  std::uint32_t take_line() {
    if (free_ != 0) {
      const std::uint32_t l = free_;
      free_ = line_[l].next;
      line_[l] = Line{};
      return l;
    }
    line_.emplace_back();
    return static_cast<std::uint32_t>(line_.size() - 1);
  }
  /// Moves buckets into the empty heap until it holds the earliest keys (or none are left).
  void settle() {
    while (heap_.empty()) {
      if (cur_ < nb_) {
        ++cur_;
      } else {
        // Past the horizon: spread the overflow over a new one.
        if (over_.empty()) return;
        spill_.swap(over_);
        over_.clear();
        times_.clear();
        for (const std::uint32_t k : spill_) times_.push_back(rec_[k].t);
        horizon();
        for (const std::uint32_t k : spill_) insert(k, rec_[k].t);
        spill_.clear();
        continue;
      }
      if (cur_ >= nb_) continue;
      if (cur_ + 1 < nb_) __builtin_prefetch(&line_[cur_ + 1]);
      // Bucket cur_ (≥ 1: bucket 0's keys go to the heap at once) into the heap, its extra
      // lines back to the pool.
      auto l = static_cast<std::uint32_t>(cur_);
      do {
        Line& line = line_[l];
        for (std::uint32_t a = 0; a < line.count; ++a) {
          const std::uint32_t k = line.item[a];
          heap_.push_back({rec_[k].t, k, rec_[k].rank});
          up(heap_.size() - 1);
        }
        const std::uint32_t next = line.next;
        line.count = 0;
        line.next = 0;
        if (l != cur_) {
          line.next = free_;
          free_ = l;
        }
        l = next;
      } while (l != 0);
    }
  }
  void place(std::size_t p, const detail::Key& k) {
    heap_[p] = k;
    rec_[k.i].where = kHeapBit | static_cast<std::uint32_t>(p);
  }
  void up(std::size_t p) {
    detail::heap_up(heap_, p, [this](std::size_t q, const detail::Key& k) { place(q, k); });
  }
  void down(std::size_t p) {
    detail::heap_down(heap_, p, [this](std::size_t q, const detail::Key& k) { place(q, k); });
  }

  std::vector<Rec> rec_;
  std::vector<detail::Key> heap_;
  std::vector<Line> line_;  // line b < nb_: bucket b's first line; beyond: the chain pool
  std::vector<std::uint32_t> over_, spill_;
  std::vector<double> times_;  // horizon(): the keys to spread
  std::uint32_t free_ = 0;     // first free pool line (0: none)
  std::size_t nb_ = 1, cur_ = 0;
  double lo_ = 0.0, inv_w_ = 1.0;
};

}  // namespace spoutdem::collisions

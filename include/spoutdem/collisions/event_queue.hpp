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
// Measured by bench_collisions (BM_Queue*, elastic gas of 1e5 spheres at packing fraction 0.3,
// one core, GCC 12 -O3): tournament tree 167 k, indexed heap 172 k (level, within noise), lazy
// heap 153 k collisions/s; the queue is a small share of the cost (predictions dominate).
// Since the other costs fell (issue 10) the queue took 13-25 % of a dense bed's time, most of it
// cache misses on the tree's lower levels: the calendar, which touches one bucket slot and a
// heap of a few entries per re-key, is the default (EngineParams::queue). Measured against the
// tree alternating in one session: BM_SettlingBed 1013 / 1043 / 933 k against 944 / 944 / 840 k
// collisions/s (+8 %), BM_PeerCase/29/300 214 / 217 / 236 k against 185 / 200 / 228 k (+7 %),
// BM_PeerCase/29/500 403 / 412 k against 391 / 392 k (+4 %). Every queue gives the same bits.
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

// A binary min-heap of keys with a position index (pos[key.i] = its slot), shared by
// IndexedHeap and CalendarQueue.
inline void heap_place(std::vector<Key>& heap, std::vector<std::uint32_t>& pos, std::size_t p,
                       const Key& k) {
  heap[p] = k;
  pos[k.i] = static_cast<std::uint32_t>(p);
}
inline void heap_up(std::vector<Key>& heap, std::vector<std::uint32_t>& pos, std::size_t p) {
  const Key k = heap[p];
  while (p > 0) {
    const std::size_t q = (p - 1) / 2;
    if (!before(k, heap[q])) break;
    heap_place(heap, pos, p, heap[q]);
    p = q;
  }
  heap_place(heap, pos, p, k);
}
inline void heap_down(std::vector<Key>& heap, std::vector<std::uint32_t>& pos, std::size_t p) {
  const Key k = heap[p];
  const std::size_t n = heap.size();
  for (;;) {
    std::size_t c = 2 * p + 1;
    if (c >= n) break;
    if (c + 1 < n && before(heap[c + 1], heap[c])) ++c;
    if (!before(heap[c], k)) break;
    heap_place(heap, pos, p, heap[c]);
    p = c;
  }
  heap_place(heap, pos, p, k);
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
  void up(std::size_t p) { detail::heap_up(heap_, pos_, p); }
  void down(std::size_t p) { detail::heap_down(heap_, pos_, p); }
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
/// floor((t − lo) / w) over a horizon [lo, hi) of B buckets (B ≈ n / 2, the horizon the finite
/// keys span at build(); keys beyond it wait in an overflow bucket, re-spread when the calendar
/// reaches it). Only the keys of the current bucket and earlier sit in the heap, ordered by
/// (time, rank); a later bucket is an unsorted list, entered and left in O(1). Because the
/// bucket index is a non-decreasing function of t, every key in a later bucket is strictly later
/// than every key in the heap: the heap's top is the global minimum, ties to the lower rank,
/// exactly as the other queues. A re-key touches one list slot and a heap of a few entries
/// instead of a leaf-to-root path through a tree of n leaves.
class CalendarQueue {
 public:
  void reset(std::size_t n, const std::uint32_t* rank = nullptr) {
    rank_.resize(n);
    where_.assign(n, kNone);
    slot_.assign(n, 0);
    for (std::size_t k = 0; k < n; ++k) rank_[k] = detail::rank_of(rank, k);
    heap_.clear();
    nb_ = std::max<std::size_t>(1, n / 2);
    if (bucket_.size() < nb_ + 1) bucket_.resize(nb_ + 1);
    for (auto& b : bucket_) b.clear();
    lo_ = 0.0;
    inv_w_ = static_cast<double>(nb_);  // horizon [0, 1) until build() or a re-spread
    cur_ = 0;
  }
  template <class KeyOf>
  void build(std::size_t n, const std::uint32_t* rank, KeyOf&& key) {
    reset(n, rank);
    keys_.resize(n);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t k = 0; k < n; ++k) {
      const double t = key(static_cast<std::uint32_t>(k));
      keys_[k] = t;
      if (t < std::numeric_limits<double>::infinity()) {
        lo = std::min(lo, t);
        hi = std::max(hi, t);
      }
    }
    if (lo <= hi) horizon(lo, hi);
    for (std::size_t k = 0; k < n; ++k) insert(static_cast<std::uint32_t>(k), keys_[k]);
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

 private:
  static constexpr std::uint32_t kNone = 0xffffffffu;  // no key (never)
  static constexpr std::uint32_t kHeap = 0xfffffffeu;

  void horizon(double lo, double hi) {
    lo_ = lo;
    const double span = hi - lo;
    inv_w_ =
        span > 0.0 ? static_cast<double>(nb_) / (span * (1.0 + 1e-9)) : static_cast<double>(nb_);
    cur_ = 0;
  }
  std::size_t index(double t) const {
    const double x = (t - lo_) * inv_w_;
    if (!(x >= 0.0)) return 0;
    if (x >= static_cast<double>(nb_)) return nb_;  // overflow
    return static_cast<std::size_t>(x);
  }
  void insert(std::uint32_t i, double t) {
    if (!(t < std::numeric_limits<double>::infinity())) {
      where_[i] = kNone;
      return;
    }
    const std::size_t b = index(t);
    if (b <= cur_) {
      where_[i] = kHeap;
      slot_[i] = static_cast<std::uint32_t>(heap_.size());
      heap_.push_back({t, i, rank_[i]});
      up(heap_.size() - 1);
      return;
    }
    where_[i] = static_cast<std::uint32_t>(b);
    slot_[i] = static_cast<std::uint32_t>(bucket_[b].size());
    bucket_[b].push_back({t, i, rank_[i]});
  }
  void remove(std::uint32_t i) {
    const std::uint32_t w = where_[i];
    if (w == kNone) return;
    const std::size_t s = slot_[i];
    if (w == kHeap) {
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
    } else {
      std::vector<detail::Key>& b = bucket_[w];
      const detail::Key last = b.back();
      b.pop_back();
      if (s < b.size()) {
        b[s] = last;
        slot_[last.i] = static_cast<std::uint32_t>(s);
      }
    }
    where_[i] = kNone;
  }
  /// Moves buckets into the empty heap until it holds the earliest keys (or none are left).
  void settle() {
    while (heap_.empty()) {
      if (cur_ < nb_) {
        ++cur_;
      } else {
        // Past the horizon: spread the overflow over a new one.
        std::vector<detail::Key>& over = bucket_[nb_];
        if (over.empty()) return;
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (const detail::Key& k : over) {
          lo = std::min(lo, k.t);
          hi = std::max(hi, k.t);
        }
        spill_.swap(over);
        horizon(lo, hi);
        for (const detail::Key& k : spill_) insert(k.i, k.t);
        spill_.clear();
        continue;
      }
      if (cur_ >= nb_) continue;
      std::vector<detail::Key>& b = bucket_[cur_];
      for (const detail::Key& k : b) {
        where_[k.i] = kHeap;
        slot_[k.i] = static_cast<std::uint32_t>(heap_.size());
        heap_.push_back(k);
        up(heap_.size() - 1);
      }
      b.clear();
    }
  }
  void place(std::size_t p, const detail::Key& k) { detail::heap_place(heap_, slot_, p, k); }
  void up(std::size_t p) { detail::heap_up(heap_, slot_, p); }
  void down(std::size_t p) { detail::heap_down(heap_, slot_, p); }

  std::vector<std::uint32_t> rank_, where_, slot_;
  std::vector<detail::Key> heap_, spill_;
  std::vector<std::vector<detail::Key>> bucket_;  // nb_ buckets and the overflow
  std::vector<double> keys_;
  std::size_t nb_ = 1, cur_ = 0;
  double lo_ = 0.0, inv_w_ = 1.0;
};

}  // namespace spoutdem::collisions

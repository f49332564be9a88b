// Scheduling for the event-driven engine: a priority queue over per-particle minima. Each
// particle holds only its earliest predicted event (event_engine.hpp); the queue orders entries
// by the key (time, rank), the rank given at reset (the engine passes each sphere's store index,
// so that its tie-breaks do not depend on its internal order), and nothing depends on pointer
// values or insertion order. Invalidation is cheap: a stale event is detected by the partner's
// event counter when it reaches the top, and the particle is re-predicted then.
//
// Three interchangeable queues with the same interface (reset / build / set / top / top_time;
// build(n, rank, key) is reset(n, rank) followed by set(k, key(k)) for every k):
//  - TournamentTree: complete binary tree of (time, rank) winners; set() walks leaf to root and
//    stops as soon as a node is unchanged; build() fills the leaves and then every node bottom-up
//    in one sequential pass (a flow step starts with every sphere keyed). No allocation in the
//    loop. (A 4-ary tree, four
//    siblings per cache line, measured level with it on the phi = 0.3 gas of 1e5 spheres.)
//  - IndexedHeap: binary min-heap with a position index (decrease/increase key in place).
//  - LazyHeap: std::push_heap of (time, index, stamp); a re-keyed particle leaves its old entry
//    behind, dropped when it surfaces (the textbook "binary heap with lazy deletion").
// Measured by bench_collisions (BM_Queue*, elastic gas of 1e5 spheres at packing fraction 0.3,
// one core, GCC 12 -O3): tournament tree 167 k, indexed heap 172 k (level, within noise), lazy
// heap 153 k collisions/s; the queue is a small share of the cost (predictions dominate). The
// tournament tree is the default (no allocation in the loop, simplest invariant).
// Times in s.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace spoutdem::collisions {

enum class QueueKind { tournament_tree, indexed_heap, lazy_heap };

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
    const detail::Key k = heap_[p];
    while (p > 0) {
      const std::size_t q = (p - 1) / 2;
      if (!detail::before(k, heap_[q])) break;
      place(p, heap_[q]);
      p = q;
    }
    place(p, k);
  }
  void down(std::size_t p) {
    const detail::Key k = heap_[p];
    const std::size_t n = heap_.size();
    for (;;) {
      std::size_t c = 2 * p + 1;
      if (c >= n) break;
      if (c + 1 < n && detail::before(heap_[c + 1], heap_[c])) ++c;
      if (!detail::before(heap_[c], k)) break;
      place(p, heap_[c]);
      p = c;
    }
    place(p, k);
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

}  // namespace spoutdem::collisions

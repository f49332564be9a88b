// Private to the collisions module: what the two lanes of a two-lane flow step share
// (search_nlist.cpp): each lane's published lower bound of the event keys it may still run, the
// mailbox through which the other lane re-keys its spheres, and the handshake for the rare
// reallocation of a structure both read. See NeighbourLists::advance for the scheme.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace spoutdem::collisions::detail {

/// An event's place in the serial order: its time, then the rank (store index) of its sphere.
struct LaneKey {
  double t;
  std::uint32_t rank;
  bool operator<(const LaneKey& o) const { return t < o.t || (t == o.t && rank < o.rank); }
};

/// A key one lane writes and the other reads, both fields at once (a sequence lock with one
/// writer). The writer's release at the end of store() orders everything it wrote before it
/// (the events it ran) before a reader's load() that returns the new key.
class PublishedKey {
 public:
  void store(LaneKey k) {
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    t_.store(k.t, std::memory_order_relaxed);
    rank_.store(k.rank, std::memory_order_relaxed);
    seq_.store(s + 2, std::memory_order_release);
  }
  LaneKey load() const {
    for (;;) {
      const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
      const double t = t_.load(std::memory_order_relaxed);
      const std::uint32_t r = rank_.load(std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_acquire);
      const std::uint64_t s2 = seq_.load(std::memory_order_relaxed);
      if (s1 == s2 && (s1 & 1) == 0) return {t, r};
    }
  }

 private:
  std::atomic<std::uint64_t> seq_{0};
  std::atomic<double> t_{0.0};
  std::atomic<std::uint32_t> rank_{0};
};

/// A new key of one of a lane's spheres, found by the other lane's event.
struct Mail {
  std::uint32_t i;
  double t;
};

/// One producer (the other lane), one consumer (the owner). Posts are rare (a pair across the
/// cut): a mutex-guarded vector, its count readable without the lock.
class Mailbox {
 public:
  void post(std::uint32_t i, double t) {
    const std::lock_guard<std::mutex> lock(m_);
    in_.push_back({i, t});
    posted_.fetch_add(1, std::memory_order_release);
  }
  bool empty() const { return posted_.load(std::memory_order_acquire) == taken_; }
  /// Calls f on every mail posted so far, in posting order; returns how many were ever taken.
  template <class F>
  std::uint64_t drain(F&& f) {
    if (empty()) return taken_;
    {
      const std::lock_guard<std::mutex> lock(m_);
      out_.swap(in_);
    }
    for (const Mail& m : out_) f(m);
    taken_ += out_.size();
    out_.clear();
    return taken_;
  }

 private:
  std::mutex m_;
  std::vector<Mail> in_, out_;
  std::atomic<std::uint64_t> posted_{0};
  std::uint64_t taken_ = 0;  // the consumer's
};

/// One lane's side of the protocol, on cache lines of its own.
struct alignas(64) LaneShared {
  PublishedKey bound;  // no key below it will run on this lane (except those the other mails it)
  alignas(64) std::atomic<std::uint64_t> drained{0};  // mails taken, stored after `bound`
  alignas(64) std::atomic<int> parked{0};  // at a safe point: holds no pointer into the structures
  alignas(64) Mailbox mail;                // keys the other lane sends to this one
};

struct LaneSync {
  LaneShared lane[2];
  alignas(64) std::atomic<int> abort{0};     // stop both lanes (a bound broken, an error)
  alignas(64) std::atomic<int> grow_req{0};  // a lane waits for the other to park
  std::mutex grow_mutex;
};

/// A spinning wait's pause: the CPU's pause for a millisecond or two (a wait at the cut lasts a
/// few events, microseconds, at most some hundreds of them), then a yield, then short sleeps: on
/// a machine whose cores are busy with other work the lane waited for may not be running, and a
/// lane that kept spinning would hold the core it needs (sleeping sooner cost the Yue bed 1.5×
/// on an idle machine: the waits there reach a tenth of a millisecond).
inline void lane_pause(unsigned& spins) {
  ++spins;
  if (spins < 65536) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  } else if (spins < 65600) {
    std::this_thread::yield();
  } else {
    std::this_thread::sleep_for(std::chrono::microseconds(20));
  }
}

}  // namespace spoutdem::collisions::detail

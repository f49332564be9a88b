// Private to the collisions module: the event core, written once. Prediction (walls and pair
// candidates), execution (stale check, pair and wall collisions, re-prediction), the end of the
// step and the overlap count, over the flight states of flight_set.hpp. The neighbour search is
// the policy the core is built with (CRTP): a Search class derives from EventCore<Search> and
// provides
//   template <class F> void for_each_candidate(std::uint32_t i, F&& f)
//       every sphere k ≠ i that i can touch before its next structure event (a superset is fine);
//   double structure_time(std::uint32_t i) const
//       when i's neighbour structure must change (a cell-face crossing, a neighbourhood exit);
//   void structure_event(std::uint32_t i, double t)
//       that change, leaving i's predictions valid (it may add candidates or re-predict i);
//   void predict_structure(std::uint32_t i, double now)
//       schedules i's next structure event after its path changed;
//   void after_wall_placement(std::uint32_t i)
//       a sphere was moved exactly onto a wall (a large sphere's cell box may change);
//   void prefetch(std::uint32_t i) const
//       asks for the memory of i's neighbour structure that its next prediction reads (a hint:
//       may do nothing);
//   void prefetch_candidates(std::uint32_t i) const
//       asks for the flights of i's candidates (a hint: may do nothing);
//   CandidateList candidates(std::uint32_t i) const   (optional: HasCandidateList)
//       the candidates of for_each_candidate as one array, predicted as they are (others are
//       gathered first), and needed by predict_all_once;
//   static constexpr bool kRepredictsAtStructure
//       whether every structure event predicts the sphere afresh: then a prediction may drop the
//       contacts after the sphere's own structure event (they are found again when it happens),
//       the peer's "first event no later than the neighbour-list update" (Smallenburg 2022).
// Policies: CellCrossings (search_cells.hpp) and NeighbourLists (search_nlist.hpp).
#pragma once

#include <omp.h>

#include <concepts>
#include <cstdint>
#include <vector>

#include "flight_set.hpp"
#include "spoutdem/collisions/event_queue.hpp"

namespace spoutdem::collisions::detail {

// A pair that has just collided with each other cannot meet again on straight lines before one
// of them has another collision (in the same periodic image). Right after the collision they
// touch to round-off (gap² ~ 1e-13 σ² for coordinates up to 10³ σ), and a grazing or e_n = 0
// contact may then look "approaching" by round-off: below this gap² / σ² such a pair is not
// re-predicted. Far above round-off, far below any genuine approach of another image.
inline constexpr double kJustCollided = 1e-10;

// Best::aux of a partner found by consider() until store_best() reads its event counter (an
// event counter counts one step's collisions of a sphere: far below this).
inline constexpr std::uint32_t kUnread = 0xffffffffu;

/// A policy's candidates of one sphere as one array.
struct CandidateList {
  const std::uint32_t* index;
  std::uint32_t count;
};
/// A policy that holds each sphere's candidates as one array (the neighbour lists).
template <class Search>
concept HasCandidateList = requires(const Search& s) {
  { s.candidates(0u) } -> std::same_as<CandidateList>;
};

template <class Search>
class EventCore : public FlightSet {
 public:
  /// Time of sphere i's next event: its earliest collision or structure event.
  double key(std::uint32_t i) const {
    const double s = self().structure_time(i);
    return book_[i].best.t < s ? book_[i].best.t : s;
  }

  /// Asks for the memory an event of sphere i reads first (a hint).
  void prefetch_event(std::uint32_t i) const {
    __builtin_prefetch(&book_[i]);
    __builtin_prefetch(&flight_[i]);
  }
  /// Executes the earliest event of sphere i, due at τ = t; returns the spheres re-keyed.
  Rekeyed execute(std::uint32_t i, double t);
  /// Pairs and sphere–wall contacts overlapping beyond 1e-9 σ at the spheres' own times; the
  /// deepest in stats_.deepest_overlap.
  std::uint64_t count_overlaps();
  /// Synchronises every sphere at the end of the step and writes the state back into p.
  StepStats finish(particles::ParticleStore& p);

 protected:
  EventCore(const geometry::Vessel& vessel, const EngineParams& params)
      : FlightSet(vessel, params) {}

  /// Sphere i's earliest collision from `now` (walls, then every candidate) and its next
  /// structure event.
  void predict(std::uint32_t i, double now);
  /// predict(i, now) for every sphere, each pair's contact computed once instead of once from
  /// each side; the same predictions as the loop over predict() wherever they can be executed.
  /// Needs symmetric candidates (k a candidate of i exactly when i is one of k) as one array
  /// (candidates()): the neighbour lists. See the definition for why the result is that of the
  /// loop.
  /// (A member template: a policy without the array, instantiated with the class, never
  /// instantiates it.)
  template <HasCandidateList S = Search>
  void predict_all_once(double now);
  /// Keeps in b the earlier of b and i's contact with k (equal times: the lower rank).
  /// Contacts after `cut` (and after the step) may be dropped.
  void consider(std::uint32_t i, std::uint32_t k, double now, Best& b, double cut = kNever) const;
  /// Stores b as i's earliest collision. A partner found by consider() gets its event counter
  /// here, read once for the final partner rather than at every improvement (it does not
  /// change while i is predicted): one bookkeeping line, not one per improvement. A kept
  /// earlier prediction keeps the counter it was made with (a partner that collided since
  /// makes it stale).
  void store_best(std::uint32_t i, Best b) {
    if (b.partner < kWallBase && b.aux == kUnread) b.aux = book_[b.partner].ver;
    book_[i].best = b;
  }
  /// consider(i, k, now, b, cut) for the m candidates idx[0..m), their contacts computed as one
  /// batch (predict_pairs): the same b.
  void consider_all(std::uint32_t i, const std::uint32_t* idx, std::uint32_t m, double now, Best& b,
                    double cut);
  /// consider()'s limit: the earliest of the best so far, the step's end and the cut, plus an
  /// absolute margin of 1e-12 of the step (an exact tie at the limit is kept, for rank).
  double limit(const Best& b, double cut) const {
    double l = b.t < tend_ ? b.t : tend_;
    if (cut < l) l = cut;
    return l + 1e-12 * tend_;
  }
  /// The calling lane's batch buffers (tl_lane), room for m candidates.
  struct Batch {
    std::vector<double> t, gap2;
  };
  Batch& batch_room(std::uint32_t m) {
    Batch& b = batch_[tl_lane];
    if (b.t.size() < m) {
      b.t.resize(m);
      b.gap2.resize(m);
    }
    return b;
  }
  /// The walls sphere i moves towards (never the wall it has just hit).
  void consider_walls(std::uint32_t i, double now, Best& b) const;

 private:
  Batch batch_[2];                       // consider_all(): contact times and gaps, per lane
  std::vector<std::uint32_t> gathered_;  // predict(): a policy's candidates, for consider_all

  Search& self() { return static_cast<Search&>(*this); }
  const Search& self() const { return static_cast<const Search&>(*this); }
};

// Out of the class: instantiated once, in the policy's own translation unit (search_*.cpp).

template <class Search>
Rekeyed EventCore<Search>::execute(std::uint32_t i, double t) {
  // In a large bed the spheres of consecutive events are far apart in memory: ask for what the
  // predictions after this event read while the event itself is computed.
  self().prefetch(i);
  if (self().structure_time(i) < book_[i].best.t) {
    self().structure_event(i, t);
    return {i};
  }
  const Best e = book_[i].best;
  if (e.partner < kWallBase) {
    const std::uint32_t j = e.partner;
    if (book_[j].ver != e.aux) {  // the partner collided since: predict again
      ++st().stale_events;
      predict(i, t);
      return {i};
    }
    self().prefetch(j);
    do_pair(i, j, t);
    self().prefetch_candidates(j);  // j's misses overlap i's prediction
    predict(i, t);
    predict(j, t);
    return {i, j};
  }
  const std::uint32_t code = e.partner - kWallBase;
  place_on_wall(i, code, t);
  self().after_wall_placement(i);
  wall_impulse(i, code, t);
  predict(i, t);
  return {i};
}

template <class Search>
std::uint64_t EventCore<Search>::count_overlaps() {
  // Counted on every thread without the report (a sum of integers: the same on any number);
  // when there is an overlap (never, in a sound step) counted again on one, in index order, for
  // the deepest one's report. Only a policy whose candidates are an array (the neighbour
  // lists) is read from several threads: the cell crossings' scan deduplicates large spheres
  // with a shared stamp.
  const auto count_all = [&](bool note) {
    std::uint64_t count = 0;
    const std::uint32_t n = size();
    const int nt = note || !HasCandidateList<Search> ? 1 : threads();
#pragma omp parallel for num_threads(nt) schedule(static) reduction(+ : count) if (nt > 1)
    for (std::uint32_t i = 0; i < n; ++i) {
      self().for_each_candidate(i, [&](std::uint32_t k) {
        if (k > i && pair_overlaps(i, k, note)) ++count;
      });
      count += static_cast<std::uint64_t>(wall_overlaps(i, note));
    }
    return count;
  };
  const std::uint64_t count = count_all(false);
  return count == 0 ? 0 : count_all(true);
}

template <class Search>
StepStats EventCore<Search>::finish(particles::ParticleStore& p) {
  synchronise();
  if (params_.check_overlaps) stats_.overlaps = count_overlaps();
  return write_back(p);
}

template <class Search>
void EventCore<Search>::predict(std::uint32_t i, double now) {
  self().prefetch_candidates(i);  // their misses overlap the structure prediction's
  self().predict_structure(i, now);
  const double cut = Search::kRepredictsAtStructure ? self().structure_time(i) : kNever;
  Best b{kNever, kNoParticle, 0};
  consider_walls(i, now, b);
  if constexpr (HasCandidateList<Search>) {
    const CandidateList c = self().candidates(i);
    consider_all(i, c.index, c.count, now, b, cut);
  } else {
    // Gathered first, then predicted as one batch as the lists are (a candidate offered twice,
    // a large sphere in several cells, changes no minimum).
    gathered_.clear();
    self().for_each_candidate(i, [&](std::uint32_t k) { gathered_.push_back(k); });
    consider_all(i, gathered_.data(), static_cast<std::uint32_t>(gathered_.size()), now, b, cut);
  }
  store_best(i, b);
}

template <class Search>
void EventCore<Search>::consider_all(std::uint32_t i, const std::uint32_t* idx, std::uint32_t m,
                                     double now, Best& b, double cut) {
  Batch& batch = batch_room(m);
  const double* tbuf = batch.t.data();
  const double* gbuf = batch.gap2.data();
  // consider()'s limit at the first candidate, kept for all: a contact it would have cut at a
  // later candidate's tighter limit comes after the best so far, so it is not taken either way.
  predict_pairs(flight_[i], flight_.data(), idx, m, img_, now, limit(b, cut), batch.t.data(),
                batch.gap2.data());
  // consider()'s checks, in any order: the minimum of (time, rank) does not depend on it.
  const std::uint32_t last = book_[i].last;
  for (std::uint32_t a = 0; a < m; ++a) {
    double t = tbuf[a];
    if (!(t < tend_)) continue;  // beyond the step, or never
    if (t < now) t = now;
    if (t > b.t) continue;
    const std::uint32_t k = idx[a];
    if (t == b.t && rank(k) > rank(b.partner)) continue;
    if (k == last && book_[k].last == i) {
      const double s = flight_[i].r + flight_[k].r;
      if (gbuf[a] < kJustCollided * s * s) continue;
    }
    b = Best{t, k, kUnread};
    __builtin_prefetch(&book_[k]);
  }
}

template <class Search>
template <HasCandidateList S>
void EventCore<Search>::predict_all_once(double now) {
  // Every pair contact is a pure function of the two flights, the image and `now`, with bits
  // symmetric in the two (x_a − x_b = −(x_b − x_a) and (−r)(−v) = r v exactly, nearbyint is odd):
  // computed once, it is what each side's consider() computes. Each side keeps the lexicographic
  // minimum of (time, rank) over its walls and candidates, which does not depend on the order in
  // which they are offered, and offer() drops exactly what consider()'s limit and checks drop on
  // that side. The one difference from the loop: a side whose only contacts come after its
  // structure event (the cut) may keep none here where the loop's weaker cut kept one;
  // that side's key is its structure event either way, which predicts it afresh
  // (kRepredictsAtStructure), so no executed event differs.
  //
  // On several threads (threads()) each takes a range of spheres and offers a pair's contact to
  // both sides when both are its own, else it keeps the offer to the other side (a sphere of a
  // later range) for the owner of that range, which takes it after them all: each side's minimum
  // over the same offers, so the same bits on any number of threads.
  const std::uint32_t n = size();
  const double margin = 1e-12 * tend_;
  const int nt = threads();
#pragma omp parallel for num_threads(nt) schedule(static) if (nt > 1)
  for (std::uint32_t i = 0; i < n; ++i) {
    self().predict_structure(i, now);
    Best b{kNever, kNoParticle, 0};
    consider_walls(i, now, b);
    book_[i].best = b;
  }
  const auto cut_of = [&](std::uint32_t i) {
    return Search::kRepredictsAtStructure ? self().structure_time(i) : kNever;
  };
  // consider()'s checks after the prediction, for side i with partner k.
  const auto offer = [&](std::uint32_t i, std::uint32_t k, double t, double gap2) {
    Best& b = book_[i].best;
    if (t > cut_of(i) + margin) return;  // dropped (after i's structure event)
    if (t > b.t || (t == b.t && rank(k) > rank(b.partner))) return;
    if (book_[i].last == k && book_[k].last == i) {
      const double s = flight_[i].r + flight_[k].r;
      if (gap2 < kJustCollided * s * s) return;
    }
    b = Best{t, k, kUnread};
  };
  // The pairs of higher index as one batch (predict_pairs), without a limit: a contact that
  // consider()'s limit would have cut comes after both sides' limits, and offer() drops it on
  // either side (after the cut, after the best so far or beyond the step).
  struct Offer {
    std::uint32_t to, from;
    double t, gap2;
  };
  std::vector<std::vector<Offer>> later(static_cast<std::size_t>(nt));
#pragma omp parallel num_threads(nt) if (nt > 1)
  {
    const auto r = static_cast<std::uint32_t>(omp_get_thread_num());
    const auto m_threads = static_cast<std::uint32_t>(omp_get_num_threads());
    const auto range = [&](std::uint32_t q) {
      return static_cast<std::uint32_t>(static_cast<std::uint64_t>(n) * q / m_threads);
    };
    const std::uint32_t lo = range(r), hi = range(r + 1);
    std::vector<std::uint32_t> higher;
    std::vector<double> tb, gb;
    std::vector<Offer>& mine = later[r];
    for (std::uint32_t i = lo; i < hi; ++i) {
      self().prefetch_candidates(i);
      const CandidateList c = self().candidates(i);
      if (higher.size() < c.count) {
        higher.resize(c.count);
        tb.resize(c.count);
        gb.resize(c.count);
      }
      std::uint32_t m = 0;
      for (std::uint32_t a = 0; a < c.count; ++a)
        if (c.index[a] > i) higher[m++] = c.index[a];
      predict_pairs(flight_[i], flight_.data(), higher.data(), m, img_, now, kNever, tb.data(),
                    gb.data());
      for (std::uint32_t a = 0; a < m; ++a) {
        double t = tb[a];
        if (!(t < tend_)) continue;  // beyond the step, or never
        if (t < now) t = now;
        offer(i, higher[a], t, gb[a]);
        if (higher[a] < hi) {
          offer(higher[a], i, t, gb[a]);
        } else {
          mine.push_back({higher[a], i, t, gb[a]});
        }
      }
    }
#pragma omp barrier
    for (std::uint32_t q = 0; q < r; ++q)
      for (const Offer& o : later[q])
        if (o.to >= lo && o.to < hi) offer(o.to, o.from, o.t, o.gap2);
  }
#pragma omp parallel for num_threads(nt) schedule(static) if (nt > 1)
  for (std::uint32_t i = 0; i < n; ++i) store_best(i, book_[i].best);
}

template <class Search>
inline void EventCore<Search>::consider(std::uint32_t i, std::uint32_t k, double now, Best& b,
                                        double cut) const {
  const Flight& a = flight_[i];
  const Flight& c = flight_[k];
  // Contacts after the best so far (or the step's end, or the cut) are dropped before the
  // square root; the absolute margin (1e-12 of the step) keeps an exact tie at the limit, which
  // rank decides.
  const PairPrediction pp = predict_pair(a, c, img_, now, limit(b, cut));
  double t = pp.t;
  if (!(t < tend_)) return;  // beyond the step, or never
  if (t < now) t = now;
  if (t > b.t || (t == b.t && rank(k) > rank(b.partner))) return;
  if (book_[i].last == k && book_[k].last == i) {
    const double s = a.r + c.r;
    if (pp.gap2 < kJustCollided * s * s) return;
  }
  b = Best{t, k, kUnread};        // the partner's event counter is read by store_best()
  __builtin_prefetch(&book_[k]);  // ... so ask for its line now
}

template <class Search>
void EventCore<Search>::consider_walls(std::uint32_t i, double now, Best& b) const {
  const Flight& f = flight_[i];
  for (int k = 0; k < 3; ++k) {
    if (g_.periodic[k]) continue;
    const WallPrediction w = predict_wall(f, k, g_.length[k]);
    if (!(w.t < tend_)) continue;
    const std::uint32_t partner = kWallBase + static_cast<std::uint32_t>(2 * k + w.side);
    if (book_[i].last == partner) continue;  // cannot hit the same wall twice in a row
    const double t = w.t < now ? now : w.t;
    if (t < b.t || (t == b.t && partner < b.partner)) b = Best{t, partner, 0};
  }
}

/// The four queues of event_queue.hpp, one of which runs the step (EngineParams::queue).
struct Queues {
  QueueKind kind = QueueKind::tournament_tree;
  TournamentTree tree;
  IndexedHeap heap;
  LazyHeap lazy;
  CalendarQueue calendar;
};

/// The scheduling loop: pop the earliest sphere, execute its event, re-key the spheres it
/// changed. The queue runs on internal indices (spatially close spheres share tree paths) with
/// the store index as tie-break rank, so equal times go to the lower store index whatever the
/// internal order. Every execute() either consumes a collision (at most N × cap of them), a
/// structure event (finitely many between two collisions) or a stale event (at most one per
/// re-prediction), so the loop ends.
template <class State, class Queue>
void run_events(State& s, Queue& q) {
  const std::uint32_t n = s.size();
  q.build(n, s.store_order(), [&](std::uint32_t i) { return s.key(i); });
  const double end = s.end();
  for (;;) {
    const double t = q.top_time();
    if (!(t < end)) break;
    const std::uint32_t i = q.top();
    if constexpr (requires { q.upcoming([](std::uint32_t) {}); })
      q.upcoming([&](std::uint32_t k) { s.prefetch_event(k); });
    const Rekeyed r = s.execute(i, t);
    q.set(r.a, s.key(r.a));
    if (r.b != kNoParticle) q.set(r.b, s.key(r.b));
  }
}

/// run_events with the queue q.kind names.
template <class State>
void run_with(State& s, Queues& q) {
  switch (q.kind) {
    case QueueKind::tournament_tree:
      run_events(s, q.tree);
      break;
    case QueueKind::indexed_heap:
      run_events(s, q.heap);
      break;
    case QueueKind::lazy_heap:
      run_events(s, q.lazy);
      break;
    case QueueKind::calendar:
      run_events(s, q.calendar);
      break;
  }
}

/// One flow step of policy State: load (predicting every sphere), run the events, finish.
template <class State>
StepStats advance_with(State& s, Queues& q, particles::ParticleStore& p, double t0, double dt) {
  s.load(p, t0, dt, true);
  run_with(s, q);
  return s.finish(p);
}

}  // namespace spoutdem::collisions::detail

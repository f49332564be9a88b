#include "spoutdem/collisions/event_engine.hpp"

#include <algorithm>

#include "engine_nlist.hpp"
#include "engine_state.hpp"

namespace spoutdem::collisions {

struct EventEngine::Impl {
  Impl(const geometry::Vessel& v, const EngineParams& p)
      : vessel(v), params(p), state(v, p), nlist(v, p) {}
  geometry::Vessel vessel;
  EngineParams params;
  detail::EngineState state;
  detail::NlistState nlist;
  bool used_nlist = false;  // which of the two ran the last advance()
  std::vector<EventRecord>* log = nullptr;
  TournamentTree tree;
  IndexedHeap heap;
  LazyHeap lazy;
};

namespace {

// The scheduling loop: pop the earliest sphere, execute its event, re-key the spheres it
// changed. Every execute() either consumes a collision (at most N × cap of them), a crossing
// (finitely many between two collisions) or a stale event (at most one per re-prediction), so
// the loop ends.
template <class State, class Queue>
void run_events(State& s, Queue& q) {
  const std::uint32_t n = s.size();
  q.reset(n);
  for (std::uint32_t i = 0; i < n; ++i) q.set(i, s.key(i));
  const double end = s.end();
  for (;;) {
    const double t = q.top_time();
    if (!(t < end)) break;
    const detail::Rekeyed r = s.execute(q.top(), t);
    q.set(r.a, s.key(r.a));
    if (r.b != kNoParticle) q.set(r.b, s.key(r.b));
  }
}

}  // namespace

EventEngine::EventEngine(const geometry::Vessel& vessel, const EngineParams& params)
    : impl_(std::make_unique<Impl>(vessel, params)) {}
EventEngine::~EventEngine() = default;
EventEngine::EventEngine(EventEngine&&) noexcept = default;
EventEngine& EventEngine::operator=(EventEngine&&) noexcept = default;

namespace {

// automatic: neighbour lists pay off when spheres move less than a skin per step (a dense or
// slow bed: few rebuilds, ~8 candidates per prediction); in a fast dilute gas every sphere would
// rebuild its neighbourhood several times per step and the cell list is cheaper (bench_collisions:
// BM_ElasticGas vs BM_ElasticGasCellCrossings, BM_SettlingBed*). A pure function of (p, dt), so a
// resumed run makes the same choice.
bool use_neighbour_lists(const EngineParams& params, const particles::ParticleStore& p, double dt) {
  switch (params.search) {
    case Search::cell_crossings:
      return false;
    case Search::neighbour_lists:
      return true;
    case Search::automatic:
      break;
  }
  if (p.size() == 0) return false;
  const double dmax = *std::max_element(p.diameter.begin(), p.diameter.end());
  if (auto_cell_size(p.diameter) < dmax) return false;  // large spheres: cell crossings
  double speed = 0.0;
  for (const Vec3& v : p.velocity) speed += v.norm();
  speed /= static_cast<double>(p.size());
  return speed * dt < params.skin_fraction * dmax;
}

struct Queues {
  QueueKind kind;
  TournamentTree& tree;
  IndexedHeap& heap;
  LazyHeap& lazy;
};

template <class State>
StepStats advance_with(State& s, Queues q, particles::ParticleStore& p, double t0, double dt) {
  s.load(p, t0, dt, true);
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
  }
  return s.finish(p);
}

}  // namespace

StepStats EventEngine::advance(particles::ParticleStore& p, double t0, double dt) {
  Impl& m = *impl_;
  const Queues q{m.params.queue, m.tree, m.heap, m.lazy};
  m.used_nlist = use_neighbour_lists(m.params, p, dt);
  if (m.used_nlist) return advance_with(m.nlist, q, p, t0, dt);
  return advance_with(m.state, q, p, t0, dt);
}

std::uint64_t EventEngine::count_overlaps(const particles::ParticleStore& p) const {
  detail::EngineState probe(impl_->vessel, impl_->params);
  probe.load(p, 0.0, 0.0, false);
  return probe.count_overlaps();
}

GrowthResult EventEngine::set_diameter(particles::ParticleStore& p, std::size_t i,
                                       double diameter_m, double mass_kg) {
  return detail::grow_sphere(p, i, diameter_m, mass_kg, impl_->vessel);
}

std::vector<GrowthResult> EventEngine::set_diameters(particles::ParticleStore& p,
                                                     std::span<const DiameterChange> changes) {
  return detail::grow_spheres(p, changes, impl_->vessel);
}

void EventEngine::record_events(std::vector<EventRecord>* log) {
  impl_->state.set_log(log);
  impl_->nlist.set_log(log);
}

const GridGeometry& EventEngine::grid() const {
  return impl_->used_nlist ? impl_->nlist.grid() : impl_->state.grid();
}

}  // namespace spoutdem::collisions

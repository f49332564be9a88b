#include "spoutdem/collisions/event_engine.hpp"

#include "engine_state.hpp"

namespace spoutdem::collisions {

struct EventEngine::Impl {
  Impl(const geometry::Vessel& v, const EngineParams& p) : vessel(v), params(p), state(v, p) {}
  geometry::Vessel vessel;
  EngineParams params;
  detail::EngineState state;
  TournamentTree tree;
  IndexedHeap heap;
  LazyHeap lazy;
};

namespace {

// The scheduling loop: pop the earliest sphere, execute its event, re-key the spheres it
// changed. Every execute() either consumes a collision (at most N × cap of them), a crossing
// (finitely many between two collisions) or a stale event (at most one per re-prediction), so
// the loop ends.
template <class Queue>
void run_events(detail::EngineState& s, Queue& q) {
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

StepStats EventEngine::advance(particles::ParticleStore& p, double t0, double dt) {
  detail::EngineState& s = impl_->state;
  s.load(p, t0, dt, true);
  switch (impl_->params.queue) {
    case QueueKind::tournament_tree:
      run_events(s, impl_->tree);
      break;
    case QueueKind::indexed_heap:
      run_events(s, impl_->heap);
      break;
    case QueueKind::lazy_heap:
      run_events(s, impl_->lazy);
      break;
  }
  return s.finish(p);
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

void EventEngine::record_events(std::vector<EventRecord>* log) {
  impl_->state.set_log(log);
}

const GridGeometry& EventEngine::grid() const {
  return impl_->state.grid();
}

}  // namespace spoutdem::collisions

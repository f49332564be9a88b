#include "spoutdem/collisions/event_engine.hpp"

#include <algorithm>

#include "search_cells.hpp"
#include "search_nlist.hpp"
#include "spoutdem/collisions/growth.hpp"

namespace spoutdem::collisions {

struct EventEngine::Impl {
  Impl(const geometry::Vessel& v, const EngineParams& p)
      : vessel(v), params(p), cells(v, p), nlist(v, p) {
    queues.kind = p.queue;
  }
  geometry::Vessel vessel;
  EngineParams params;
  detail::CellCrossings cells;
  detail::NeighbourLists nlist;  // keeps its structures across steps (search_nlist.hpp)
  bool used_nlist = false;       // which of the two ran the last advance()
  detail::Queues queues;
};

EventEngine::EventEngine(const geometry::Vessel& vessel, const EngineParams& params)
    : impl_(std::make_unique<Impl>(vessel, params)) {}
EventEngine::~EventEngine() = default;
EventEngine::EventEngine(EventEngine&&) noexcept = default;
EventEngine& EventEngine::operator=(EventEngine&&) noexcept = default;

namespace {

// automatic: neighbour lists pay off when spheres move less than a skin per step (a dense or
// slow bed: few rebuilds, a few candidates per prediction); in a fast dilute gas every sphere would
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

}  // namespace

StepStats EventEngine::advance(particles::ParticleStore& p, double t0, double dt) {
  Impl& m = *impl_;
  m.used_nlist = use_neighbour_lists(m.params, p, dt);
  if (m.used_nlist) return m.nlist.advance(p, t0, dt, m.queues);
  return m.cells.advance(p, t0, dt, m.queues);
}

std::uint64_t EventEngine::count_overlaps(const particles::ParticleStore& p) const {
  detail::CellCrossings probe(impl_->vessel, impl_->params);
  probe.load(p, 0.0, 0.0, false);
  return probe.count_overlaps();
}

GrowthResult EventEngine::set_diameter(particles::ParticleStore& p, std::size_t i,
                                       double diameter_m, double mass_kg) {
  return grow_sphere(p, i, diameter_m, mass_kg, impl_->vessel);
}

std::vector<GrowthResult> EventEngine::set_diameters(particles::ParticleStore& p,
                                                     std::span<const DiameterChange> changes) {
  return grow_spheres(p, changes, impl_->vessel);
}

void EventEngine::record_events(std::vector<EventRecord>* log) {
  impl_->cells.set_log(log);
  impl_->nlist.set_log(log);
}

const GridGeometry& EventEngine::grid() const {
  return impl_->used_nlist ? impl_->nlist.grid() : impl_->cells.grid();
}

}  // namespace spoutdem::collisions

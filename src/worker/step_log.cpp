#include "step_log.hpp"

#include <string>

#include <spdlog/fmt/fmt.h>

#include "spoutdem/core/logging.hpp"

namespace spoutdem::worker::detail {
namespace {

const char* kind_name(collisions::EventKind k) {
  switch (k) {
    case collisions::EventKind::pair:
      return "pair collision";
    case collisions::EventKind::wall:
      return "wall collision";
    case collisions::EventKind::cell:
      return "cell crossing";
  }
  return "event";
}

}  // namespace

void StepLog::write(const sim::StepReport& r, const geometry::Vessel& vessel) {
  if (r.overlaps > 0) {
    const collisions::OverlapReport& d = r.deepest_overlap;
    log().warn(
        "step {} (t = {:.6g} s): {} overlapping pairs or wall contacts after the step (deepest: "
        "{}, {:.3g} of the smaller diameter)",
        r.step, r.time_s, r.overlaps,
        d.partner >= 0
            ? fmt::format("particles {} and {}", d.id, d.partner_id)
            : fmt::format("particle {} into {}", d.id, sim::wall_name(d.partner, vessel)),
        d.relative);
  }
  // Say what caused a cap hit, for the first few steps where it happens (then once per 1000).
  if (r.cap_hits > 0 && (cap_reports_logged_ < 10 || r.cap_hit_steps % 1000 == 0)) {
    std::string what;
    for (const sim::CapHitReport& c : r.cap_reports) {
      const collisions::CapHit& h = c.hit;
      if (!what.empty()) what += "; ";
      what += fmt::format("particle {} at t = {:.9g} s ({}", h.id, h.time_s, kind_name(h.kind));
      what += h.partner >= 0 ? fmt::format(" with particle {})", c.partner_id)
                             : fmt::format(" with wall {})", -1 - h.partner);
    }
    log().warn(
        "step {}: {} particle(s) reached the cap of {} collisions per step and were frozen for "
        "the rest of it (most: {} events); {} (raise /collisions/tc_s or "
        "/collisions/max_events_per_particle_per_step)",
        r.step, r.cap_hits, r.cap, r.max_particle_events, what.empty() ? "wall flight" : what);
    ++cap_reports_logged_;
  }
  for (const sim::GrowthCapReport& g : r.growth_caps)
    if (g.so_far <= 10 || g.so_far % 1000 == 0)
      log().warn(
          "step {}: particle {} has no room to grow at its place; diameter capped at {:.6g} m "
          "({} such cases so far)",
          r.step, g.id, g.diameter_m, g.so_far);
}

}  // namespace spoutdem::worker::detail

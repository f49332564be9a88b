// Private to worker: the log lines of a step's report (sim::StepReport), which the step itself
// does not write: overlaps after the flight, spheres frozen at the event cap (with what caused it,
// for the first ten such steps of a run and then every 1000th), grown particles that had no room
// (the first ten and then every 1000th case).
#pragma once

#include <cstdint>

#include "spoutdem/geometry/vessel.hpp"
#include "spoutdem/sim/simulation.hpp"

namespace spoutdem::worker::detail {

class StepLog {
 public:
  /// Logs the warnings of report r (a taken or a failed step) of a scene in `vessel`.
  void write(const sim::StepReport& r, const geometry::Vessel& vessel);

 private:
  std::uint64_t cap_reports_logged_ = 0;  ///< cap-hit steps logged by this run so far
};

}  // namespace spoutdem::worker::detail

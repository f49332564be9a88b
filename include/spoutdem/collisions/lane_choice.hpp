// Whether a flow step of the neighbour lists with two threads runs its events on two lanes or
// on one (search_nlist.cpp, docs/model.md §3.3). Both give the same bits, so the choice may be
// made on wall time: the lanes wait for each other at every event near the cut, and they pay only
// when both threads run at full speed. On a machine whose cores are busy with other work a lane
// waits for a partner that is not running, and two lanes took ten times as long as one (the
// README's figures); the timed choice measures both kinds and takes the faster.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>

namespace spoutdem::collisions {

/// The job's /numerics/event_lanes.
///  - timed: two lanes when the bed splits and they have been measured faster than one
///    (LaneChooser), else one;
///  - two: two lanes whenever the bed splits (tests, benchmarks of the lanes);
///  - one: one lane always.
enum class LaneChoice : std::uint8_t { timed, two, one };

/// The timed choice. Seconds per event of each kind (one lane, two lanes), kept as a moving
/// average of the steps that ran it; each step runs the kind with the lower figure, and now and
/// then the other (a probe) in case the machine has changed: every kFirstProbe steps after a
/// probe that won, twice as many after one that lost, up to kLastProbe (so that on a loaded
/// machine the slow kind costs a fraction of a percent). The first step that may split runs two
/// lanes and the next one lane, so that both figures exist. Nothing here is in a checkpoint: a
/// resumed run measures afresh (and ends with the same bits).
class LaneChooser {
 public:
  static constexpr std::uint32_t kFirstProbe = 16;
  static constexpr std::uint32_t kLastProbe = 512;
  /// Weight of a step's figure in the moving average of the kind it ran (a probe's replaces
  /// the old figure, which is stale by then).
  static constexpr double kWeight = 0.25;

  /// Whether the next step runs two lanes; call once per step that may split, then record().
  bool two_lanes() {
    if (!known(true)) return probe(true, false);
    if (!known(false)) return probe(false, false);
    const bool best = cost_[1] < cost_[0];
    if (++since_ >= every_) {
      since_ = 0;
      return probe(!best, true);
    }
    probing_ = false;
    return best;
  }

  /// What the step two_lanes() chose cost: its wall time in the events and how many it ran.
  void record(bool two, double seconds, std::uint64_t events) {
    if (events == 0 || !(seconds >= 0.0)) {
      probing_ = false;
      return;
    }
    const double per = seconds / static_cast<double>(events);
    double& c = cost_[two ? 1 : 0];
    if (probing_) {
      const double other = cost_[two ? 0 : 1];
      if (timed_probe_) every_ = per < other ? kFirstProbe : std::min(2 * every_, kLastProbe);
      c = per;
      probing_ = false;
    } else {
      c = known(two) ? (1.0 - kWeight) * c + kWeight * per : per;
    }
    known_[two ? 1 : 0] = true;
  }

  /// The moving average of seconds per event of one kind (NaN before it first ran).
  double cost(bool two) const { return cost_[two ? 1 : 0]; }
  /// Steps between probes now.
  std::uint32_t probe_interval() const { return every_; }

 private:
  bool known(bool two) const { return known_[two ? 1 : 0]; }
  // A step of the kind not taken: a timed probe, or a first measurement (timed = false).
  bool probe(bool two, bool timed) {
    probing_ = true;
    timed_probe_ = timed;
    return two;
  }

  double cost_[2] = {std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::quiet_NaN()};
  bool known_[2] = {false, false};
  std::uint32_t since_ = 0;
  std::uint32_t every_ = kFirstProbe;
  bool probing_ = false;
  bool timed_probe_ = false;
};

}  // namespace spoutdem::collisions

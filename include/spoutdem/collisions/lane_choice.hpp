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

/// The timed choice. Seconds per event of each kind (one lane, two lanes): the median of the
/// last three steps that ran it (the smaller of two, the one of one), so that one step slowed by
/// the machine (a thread descheduled for a moment) does not switch the kind; a probe's figure
/// replaces the older ones, which are stale by then. Each step runs the kind with the lower
/// figure, and now and then the other (a probe) in case the machine has changed: every
/// kFirstProbe steps after a probe that won or a switch, twice as many after a probe that lost,
/// up to kLastProbe (so that on a loaded machine the slow kind costs a fraction of a percent).
/// The first step that may split runs two lanes and the next one lane, so that both figures
/// exist. Nothing here is in a checkpoint: a resumed run measures afresh (and ends with the same
/// bits).
class LaneChooser {
 public:
  static constexpr std::uint32_t kFirstProbe = 16;
  static constexpr std::uint32_t kLastProbe = 512;
  /// Figures a kind's estimate is the median of.
  static constexpr int kKept = 3;

  /// Whether the next step runs two lanes; call once per step that may split, then record().
  bool two_lanes() {
    if (!known(true)) return probe(true, false);
    if (!known(false)) return probe(false, false);
    const bool best = cost(true) < cost(false);
    if (best != last_best_) {
      // A switch: the kind left behind is tried again soon (it may have lost to a passing
      // disturbance).
      last_best_ = best;
      every_ = kFirstProbe;
      since_ = 0;
    }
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
    const int k = two ? 1 : 0;
    ++steps_[k];
    const double per = seconds / static_cast<double>(events);
    if (probing_) {
      if (timed_probe_) every_ = per < cost(!two) ? kFirstProbe : std::min(2 * every_, kLastProbe);
      kept_[k] = 0;
      probing_ = false;
    }
    fig_[k][next_[k]] = per;
    next_[k] = (next_[k] + 1) % kKept;
    kept_[k] = std::min(kept_[k] + 1, kKept);
  }

  /// The estimate of seconds per event of one kind (NaN before it first ran).
  double cost(bool two) const {
    const int k = two ? 1 : 0;
    const int m = kept_[k];
    if (m == 0) return std::numeric_limits<double>::quiet_NaN();
    // The newest m figures (the ring holds them at next_ - 1, next_ - 2, ...).
    double v[kKept];
    for (int a = 0; a < m; ++a) v[a] = fig_[k][(next_[k] + kKept - 1 - a) % kKept];
    std::sort(v, v + m);
    return v[(m - 1) / 2];  // 1: the one; 2: the smaller; 3: the median
  }
  /// Steps between probes now.
  std::uint32_t probe_interval() const { return every_; }
  /// Steps recorded on one lane and on two since the chooser began.
  std::uint64_t steps(bool two) const { return steps_[two ? 1 : 0]; }

 private:
  bool known(bool two) const { return kept_[two ? 1 : 0] > 0; }
  // A step of the kind not taken: a timed probe, or a first measurement (timed = false).
  bool probe(bool two, bool timed) {
    probing_ = true;
    timed_probe_ = timed;
    return two;
  }

  double fig_[2][kKept] = {};
  int next_[2] = {0, 0};
  int kept_[2] = {0, 0};
  std::uint64_t steps_[2] = {0, 0};
  std::uint32_t since_ = 0;
  std::uint32_t every_ = kFirstProbe;
  bool last_best_ = true;
  bool probing_ = false;
  bool timed_probe_ = false;
};

}  // namespace spoutdem::collisions

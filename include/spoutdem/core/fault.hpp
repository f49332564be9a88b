// Crash points for the crash-recovery tests: SPOUTDEM_DEBUG_CRASH_AT=<point>:<n> makes the process
// kill itself with SIGKILL the n-th time it reaches <point> (n from 1), exactly where a power cut
// or the out-of-memory killer could stop it. Points: `checkpoint_write` (a checkpoint's temporary
// file written, not yet fsynced and renamed) and `catalog_commit` (the rows of a catalogue
// append inserted, the transaction not yet committed). Unset, each point costs one branch on a
// cached flag. A debugging aid for tests (docs/service.md#crash-points), never for production.
#pragma once

namespace spoutdem {

/// SIGKILLs the process if SPOUTDEM_DEBUG_CRASH_AT names this point and this is its n-th hit.
void fault_point(const char* point);

}  // namespace spoutdem

// Cooperative stop: SIGTERM and SIGINT set a flag that the run loop reads at every step boundary;
// it then commits the catalogue, writes a checkpoint and exits with status 3.
#pragma once

namespace spoutdem::worker {

void install_stop_handlers();
bool stop_requested();
void request_stop();  ///< as if a signal had arrived (tests, wall-time limit)
void clear_stop();

}  // namespace spoutdem::worker

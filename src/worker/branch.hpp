// Private to worker: branching from another run's checkpoint (`spoutdem run|submit --from`;
// docs/service.md, "Starting from another run's checkpoint"): the checks that a manifest may
// continue a checkpoint's state, and the provenance written to the run folder's origin.json.
#pragma once

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "spoutdem/config/manifest.hpp"

namespace spoutdem::sim {
struct SimState;
}

namespace spoutdem::worker::detail {

/// Reads `from` (a checkpoint of any run, fully verified) as the start of the run of `m`, after
/// checking that `m` may continue it: InputError naming the first manifest value that differs
/// where it must not, or an end time not after the checkpoint's. Returns the state and fills
/// `origin` (the provenance written to origin.json). With `expected_sha256` (the checkpoint named
/// by an origin.json), a file whose SHA-256 differs is refused too.
sim::SimState branch_state(const config::ParsedManifest& m, const std::filesystem::path& from,
                           nlohmann::json& origin, const std::string& expected_sha256 = {});

}  // namespace spoutdem::worker::detail

#include "branch.hpp"

#include <spdlog/fmt/fmt.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "spoutdem/checkpoint/checkpoint.hpp"
#include "spoutdem/core/hash.hpp"

namespace spoutdem::worker::detail {
namespace fs = std::filesystem;
namespace {

/// The manifest values a branch must share with the run it starts from: they shape the state (the
/// vessel, the particles as inserted, the gas grid, the spray's nozzle count) or fix its clock
/// (step k ends at k * flow_dt_s). Everything else may change.
const char* const kBranchInvariants[] = {"/vessel", "/particles", "/gas/grid",
                                         "/numerics/flow_dt_s", "/numerics/adaptive_dt"};

}  // namespace

sim::SimState branch_state(const config::ParsedManifest& m, const fs::path& from,
                           nlohmann::json& origin, const std::string& expected_sha256) {
  const std::string where = "--from " + from.string();
  if (!fs::is_regular_file(from)) throw InputError(where, "", "no such checkpoint file");
  checkpoint::CheckpointInfo info;
  sim::SimState s;
  try {
    s = checkpoint::read_checkpoint(from, "", &info);
  } catch (const checkpoint::CorruptCheckpoint& e) {
    throw InputError(where, "", e.what());  // the file given is bad input, not a failed run
  }
  const auto parent = nlohmann::json::parse(info.manifest_json);
  const auto child = nlohmann::json::parse(m.resolved_json);
  const auto at = [](const nlohmann::json& j, const char* ptr) {
    const nlohmann::json::json_pointer p(ptr);
    return j.contains(p) ? j.at(p) : nlohmann::json();
  };
  for (const char* ptr : kBranchInvariants)
    if (at(parent, ptr) != at(child, ptr))
      throw InputError(where, ptr,
                       "differs from the checkpoint's run (" + at(parent, ptr).dump() + " there, " +
                           at(child, ptr).dump() +
                           " here); a run started from a checkpoint keeps the vessel, the "
                           "particles, the gas grid and the flow step of the run that wrote it");
  if (parent.contains("gas") != child.contains("gas"))
    throw InputError(
        where, "/gas",
        std::string("the checkpoint's run ") + (parent.contains("gas") ? "has" : "has no") +
            " gas phase, this manifest " + (child.contains("gas") ? "has" : "has none"));
  const auto nozzles = [&](const nlohmann::json& j) {
    return j.contains("spray") ? j["spray"]["nozzles"].size() : std::size_t{0};
  };
  if (nozzles(parent) != nozzles(child))
    throw InputError(where, "/spray/nozzles",
                     "the checkpoint holds the bookkeeping of " + std::to_string(nozzles(parent)) +
                         " nozzles, this manifest has " + std::to_string(nozzles(child)));
  if (!(m.config.run.end_time_s > s.time_s))
    throw InputError(where, "/run/end_time_s",
                     fmt::format("{} s is not after the checkpoint's time, {} s",
                                 m.config.run.end_time_s, s.time_s));
  Sha256 h;
  {
    std::ifstream in(from, std::ios::binary);
    std::vector<char> buf(1 << 20);
    while (in.read(buf.data(), static_cast<std::streamsize>(buf.size())) || in.gcount() > 0)
      h.update(buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  const std::string sha = h.hex();
  if (!expected_sha256.empty() && sha != expected_sha256)
    throw InputError(where, "",
                     "has changed since the job was set to start from it (SHA-256 " + sha +
                         ", origin.json records " + expected_sha256 + ")");
  origin = {{"checkpoint", fs::absolute(from).lexically_normal().string()},
            {"checkpoint_sha256", sha},
            {"job_id", parent.value("id", std::string())},
            {"manifest_sha256", info.manifest_sha256},
            {"time_s", s.time_s},
            {"step", s.step}};
  return s;
}

}  // namespace spoutdem::worker::detail

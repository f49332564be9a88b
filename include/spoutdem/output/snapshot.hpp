// ParaView snapshots of the particle phase: one HDF5 file per snapshot with the fields marked
// in_snapshot in SPOUTDEM_PARTICLE_FIELDS (position_m N×3 m, velocity_m_s N×3 m/s, diameter_m N m,
// id N), plus an XDMF 3 temporal collection (particles.xdmf) indexing every snapshot in the folder,
// one Polyvertex grid per file. With a spray the droplets likewise (droplets_<k>.h5 with id,
// nozzle, position_m, velocity_m_s, birth_time_s; droplets.xdmf). With a gas phase the gas fields
// of the same instant at the cell centres (gas_<k>.h5, gas.xdmf; layout in gas_snapshot.hpp).
// Times in s (root attribute time_s of each file).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "spoutdem/particles/particle_store.hpp"
#include "spoutdem/spray/droplet_store.hpp"

namespace spoutdem::output {

struct GasSnapshot;

/// "<series>_<index, 6 digits>.h5", series "particles", "droplets" or "gas".
std::string snapshot_file_name(std::uint64_t index, std::string_view series = "particles");

/// Writes run_dir/snapshots/particles_<index>.h5 and, given droplets, droplets_<index>.h5, given
/// gas, gas_<index>.h5 (each a temporary + rename; an existing index is overwritten, e.g. after a
/// resume) and rewrites the folder's XDMF indices. Throws RuntimeError naming the file and the
/// cause: the file that failed is left as it was (older snapshots and the indices too; a file of
/// this snapshot written before it stays, and the next index rewrite lists it). Returns the
/// particle snapshot's path.
std::filesystem::path write_snapshot(const std::filesystem::path& run_dir, std::uint64_t index,
                                     double time_s, const particles::ParticleStore& p,
                                     const spray::DropletStore* droplets = nullptr,
                                     const GasSnapshot* gas = nullptr);

/// Regenerates snapshot_dir/particles.xdmf and, where droplet or gas snapshots exist (or their
/// index does), droplets.xdmf and gas.xdmf (temporary + rename) from the snapshot files present, in
/// index order; unreadable snapshot files are skipped with a warning. Returns the path of
/// particles.xdmf.
std::filesystem::path write_xdmf_index(const std::filesystem::path& snapshot_dir);

}  // namespace spoutdem::output

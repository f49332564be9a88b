// ParaView snapshots of the particle phase: one HDF5 file per snapshot with the fields marked
// in_snapshot in SPOUTDEM_PARTICLE_FIELDS (position_m N×3 m, velocity_m_s N×3 m/s, diameter_m N m,
// id N), plus an XDMF 3 temporal collection (particles.xdmf) indexing every snapshot in the folder,
// one Polyvertex grid per file. Times in s (root attribute time_s of each file).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "spoutdem/particles/particle_store.hpp"

namespace spoutdem::output {

/// "particles_<index, 6 digits>.h5".
std::string snapshot_file_name(std::uint64_t index);

/// Writes run_dir/snapshots/particles_<index>.h5 (temporary + rename; an existing index is
/// overwritten, e.g. after a resume) and rewrites run_dir/snapshots/particles.xdmf from the folder.
/// Throws RuntimeError naming the file and the cause. Returns the snapshot's path.
std::filesystem::path write_snapshot(const std::filesystem::path& run_dir, std::uint64_t index,
                                     double time_s, const particles::ParticleStore& p);

/// Regenerates snapshot_dir/particles.xdmf (temporary + rename) from the snapshot files present,
/// in index order; unreadable snapshot files are skipped with a warning. Returns its path.
std::filesystem::path write_xdmf_index(const std::filesystem::path& snapshot_dir);

}  // namespace spoutdem::output

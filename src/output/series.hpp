// Private to the output module: what every snapshot series (particles, droplets, gas) shares. A
// series is the files <series>_<6-digit index>.h5 of the snapshots folder and its XDMF 3 temporal
// collection <series>.xdmf, rewritten from the files present after each snapshot. Every file is
// written as a temporary in the same folder and renamed over its final name, so a failure leaves
// the earlier snapshots and the previous index as they were.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "spoutdem/checkpoint/h5.hpp"
#include "spoutdem/output/gas_snapshot.hpp"

namespace spoutdem::output::detail {

/// The index of "<series>_<digits>.h5"; nullopt for any other name.
std::optional<std::uint64_t> index_of(const std::string& name, std::string_view series);

/// The regular files of the series in dir, in index order. Throws RuntimeError when dir cannot be
/// listed.
std::vector<std::pair<std::uint64_t, std::filesystem::path>> series_files(
    const std::filesystem::path& dir, std::string_view series);

/// ".<name>.tmp-<pid>" beside final_path.
std::filesystem::path temporary_for(const std::filesystem::path& final_path);

/// Writes an HDF5 image to file (temporary + rename); RuntimeError "writing snapshot FILE failed:
/// CAUSE".
void write_snapshot_image(const std::filesystem::path& file, const h5::Image& image);

/// Writes an index's text to path (temporary + rename); RuntimeError "writing PATH failed: CAUSE".
void write_index_text(const std::filesystem::path& path, const std::string& text);

/// The XDMF 3 document around the grids of one temporal collection named grid_name.
std::string xdmf_begin(std::string_view grid_name);
std::string xdmf_end();
/// A time as XDMF text that reads back as the same double.
std::string time_text(double time_s);

/// The dataset creation properties of every snapshot dataset (no modification times, so that the
/// same state gives the same bytes).
h5::Handle snapshot_dataset_properties();

// ---- the gas series (gas_snapshot.cpp)
// -----------------------------------------------------------

/// Writes dir/gas_<index>.h5 (temporary + rename); RuntimeError naming the file and the cause.
void write_gas_file(const std::filesystem::path& dir, std::uint64_t index, double time_s,
                    const GasSnapshot& gas);

/// Rewrites dir/gas.xdmf from the gas files present (unreadable ones skipped with a warning) and
/// returns its path; nullopt, writing nothing, when there is no gas file and no index yet.
std::optional<std::filesystem::path> write_gas_index(const std::filesystem::path& dir);

}  // namespace spoutdem::output::detail

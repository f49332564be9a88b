// Writing a whole file so that readers see either the old file or the complete new one: write a
// temporary in the same folder, optionally fsync it, rename it over the final name, fsync the
// folder. Every failure is a RuntimeError with the path and strerror(errno).
#pragma once

#include <cstddef>
#include <filesystem>

namespace spoutdem::checkpoint {

/// Writes `size` bytes to `tmp` (created anew), renames it to `final_path` (same folder) and, if
/// `durable`, fsyncs the file before and the folder after the rename. On failure removes `tmp`,
/// leaves `final_path` as it was (unless only the folder fsync failed) and throws RuntimeError
/// naming the file and the cause.
void write_file_atomically(const std::filesystem::path& final_path,
                           const std::filesystem::path& tmp, const void* data, std::size_t size,
                           bool durable);

/// fsync of a folder, so that a rename in it survives a crash; throws RuntimeError.
void fsync_folder(const std::filesystem::path& dir);

}  // namespace spoutdem::checkpoint

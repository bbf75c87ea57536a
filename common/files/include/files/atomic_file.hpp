// qdstar files: files that appear whole or not at all. Everything is first written to a hidden
// temporary name in the same directory, flushed to disk, then renamed over the final name.
#pragma once
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace qdstar::files {

/// Hidden temporary sibling of `final_path`: DIR/.NAME.tmp-PID (never matches snapshot_*.hdf5).
std::filesystem::path temporary_path_for(const std::filesystem::path& final_path);

/// fsync `tmp`, rename it to `final_path`, fsync the directory. Throws std::runtime_error (naming
/// the file) on failure; `tmp` is removed then.
void commit_file(const std::filesystem::path& tmp, const std::filesystem::path& final_path);

/// Write `content` to `final_path` atomically (temporary file + commit_file).
void write_file_atomic(const std::filesystem::path& final_path, std::string_view content);

/// The whole contents of `path`, or nullopt when it cannot be read (missing, a folder, no access).
std::optional<std::string> read_file(const std::filesystem::path& path);

/// The writer's process id of a temporary_path_for name (".NAME.tmp-PID", or with a writer's counter
/// after it, ".NAME.tmp-PID-N"), or 0 for any other name.
long temporary_writer(const std::string& filename);

/// Remove the temporary files (temporary_path_for names) under `root`, recursively, whose writer's
/// process is gone: what a kill -9 or a crash mid-write leaves. Files of other live processes stay;
/// this process's own stay too unless `own_are_stale` (a caller that has written nothing yet: a
/// restarted container's server is PID 1 again, and its predecessor's files carry that PID). Returns
/// how many were removed; unreadable folders are skipped.
std::size_t remove_orphan_temporaries(const std::filesystem::path& root, bool own_are_stale = false);

}  // namespace qdstar::files

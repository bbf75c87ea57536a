// qdstar files: free space on a disk, so that a write that failed on a full disk says so (whatever
// the library that failed: HDF5, SQLite, the C++ streams) instead of quoting that library's error.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>

namespace qdstar::files {

/// Bytes an unprivileged writer may still write on the file system of `path` (statvfs f_bavail x
/// f_frsize); -1 when it cannot be told.
std::int64_t free_bytes(const std::filesystem::path& path);

/// "no space left on device (DIR: N KiB free)" when the file system of `dir` has less than `margin`
/// bytes free, else "".
std::string no_space(const std::filesystem::path& dir, std::int64_t margin = std::int64_t{16} << 20);

}  // namespace qdstar::files

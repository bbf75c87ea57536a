// qdstar files: free space on a disk (see disk.hpp).
#include "files/disk.hpp"

#include <sys/statvfs.h>

namespace qdstar::files {

std::int64_t free_bytes(const std::filesystem::path& path) {
  struct statvfs s {};
  if (::statvfs(path.c_str(), &s) != 0) return -1;
  return static_cast<std::int64_t>(s.f_bavail) * static_cast<std::int64_t>(s.f_frsize);
}

std::string no_space(const std::filesystem::path& dir, std::int64_t margin) {
  const std::int64_t free = free_bytes(dir);
  if (free < 0 || free >= margin) return "";
  return "no space left on device (" + dir.string() + ": " + std::to_string(free / 1024) + " KiB free)";
}

}  // namespace qdstar::files

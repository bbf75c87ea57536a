// qdstar files: atomic file replacement with POSIX calls (open/write/fsync/rename).
#include "files/atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/types.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>

namespace qdstar::files {
namespace {

[[noreturn]] void fail(const std::string& what, const std::filesystem::path& p, int err) {
  throw std::runtime_error(what + " " + p.string() + ": " + std::strerror(err));
}

void fsync_path(const std::filesystem::path& p, int flags) {
  const int fd = ::open(p.c_str(), flags | O_CLOEXEC);
  if (fd < 0) fail("cannot open", p, errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // Some file systems do not support fsync on directories (EINVAL): not an error worth failing on.
  if (rc != 0 && err != EINVAL) fail("cannot fsync", p, err);
}

void remove_quietly(const std::filesystem::path& p) {
  std::error_code ec;
  std::filesystem::remove(p, ec);
}

}  // namespace

std::filesystem::path temporary_path_for(const std::filesystem::path& final_path) {
  std::string name = ".";  // built by appending: GCC 12 warns (-Wrestrict) on "." + std::string&&
  name += final_path.filename().string();
  name += ".tmp-";
  name += std::to_string(::getpid());
  return final_path.parent_path() / name;
}

void commit_file(const std::filesystem::path& tmp, const std::filesystem::path& final_path) {
  try {
    fsync_path(tmp, O_RDONLY);
    if (::rename(tmp.c_str(), final_path.c_str()) != 0) fail("cannot rename to", final_path, errno);
  } catch (...) {
    remove_quietly(tmp);
    throw;
  }
  const auto dir = final_path.has_parent_path() ? final_path.parent_path() : std::filesystem::path(".");
  fsync_path(dir, O_RDONLY | O_DIRECTORY);
}

void write_file_atomic(const std::filesystem::path& final_path, std::string_view content) {
  const auto tmp = temporary_path_for(final_path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot create", tmp, errno);
  const char* data = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      remove_quietly(tmp);
      fail("cannot write", tmp, err);
    }
    data += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) {
    const int err = errno;
    remove_quietly(tmp);
    fail("cannot close", tmp, err);
  }
  commit_file(tmp, final_path);
}

long temporary_writer(const std::string& filename) {
  const auto at = filename.rfind(".tmp-");
  if (filename.size() < 2 || filename[0] != '.' || at == std::string::npos || at == 0) return 0;
  // ".NAME.tmp-PID", or ".NAME.tmp-PID-N" (a writer's own counter: the checkpoint writer's, which two
  // threads of one process may run on one path).
  std::string digits = filename.substr(at + 5);
  if (const auto dash = digits.find('-'); dash != std::string::npos) {
    const std::string n = digits.substr(dash + 1);
    if (n.empty() || n.size() > 19 || n.find_first_not_of("0123456789") != std::string::npos) return 0;
    digits.resize(dash);
  }
  if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return 0;
  return std::stol(digits);
}

std::size_t remove_orphan_temporaries(const std::filesystem::path& root, bool own_are_stale) {
  namespace fs = std::filesystem;
  std::size_t removed = 0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec), end; !ec && it != end;
       it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const long pid = temporary_writer(it->path().filename().string());
    if (pid <= 0) continue;
    if (pid == static_cast<long>(::getpid())) {
      if (!own_are_stale) continue;
    } else if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) {
      continue;  // kill(pid, 0) fails with ESRCH once no process has that id (EPERM: alive, another user's)
    }
    std::error_code rm;
    if (fs::remove(it->path(), rm)) ++removed;
  }
  return removed;
}

std::optional<std::string> read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) return std::nullopt;
  return std::move(s).str();
}

}  // namespace qdstar::files

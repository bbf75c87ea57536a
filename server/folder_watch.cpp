// qdstar server: inotify on the batch jobs' folders (see folder_watch.hpp).
#include "folder_watch.hpp"

#include <poll.h>
#include <sys/inotify.h>
#include <sys/vfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

namespace qdstar::server {

std::string network_fs_name(const std::filesystem::path& path) {
  struct statfs s {};
  if (::statfs(path.c_str(), &s) != 0) return "";
  // statfs(2)'s f_type magic numbers (linux/magic.h and the file systems' own headers).
  switch (static_cast<unsigned long>(s.f_type)) {
    case 0x6969UL: return "nfs";
    case 0x517BUL: return "smb";
    case 0xFF534D42UL: return "cifs";
    case 0xFE534D42UL: return "smb2";
    case 0x0BD00BD0UL: return "lustre";
    case 0x47504653UL: return "gpfs";
    case 0x19830326UL: return "beegfs";
    case 0x00C36400UL: return "ceph";
    case 0x5346414FUL: return "afs";
    case 0x01021997UL: return "9p";
    case 0x20030528UL: return "orangefs";
    case 0x65735546UL: return "fuse";  // sshfs and the like: writes from elsewhere are not seen
    default: return "";
  }
}

FolderWatch::FolderWatch() : fd_(::inotify_init1(IN_NONBLOCK | IN_CLOEXEC)) {}

FolderWatch::~FolderWatch() {
  if (fd_ >= 0) ::close(fd_);
}

bool FolderWatch::add(const std::string& id, const std::filesystem::path& dir) {
  if (fd_ < 0) return false;
  const int wd = ::inotify_add_watch(fd_, dir.c_str(), IN_CLOSE_WRITE | IN_MOVED_TO | IN_CREATE | IN_DELETE);
  if (wd < 0) return false;
  std::lock_guard<std::mutex> lk(mu_);
  ids_[wd] = id;
  return true;
}

void FolderWatch::remove(const std::string& id) {
  std::lock_guard<std::mutex> lk(mu_);
  for (auto it = ids_.begin(); it != ids_.end();) {
    if (it->second == id) {
      (void)::inotify_rm_watch(fd_, it->first);
      it = ids_.erase(it);
    } else {
      ++it;
    }
  }
}

FolderWatch::Changes FolderWatch::wait(std::chrono::milliseconds timeout) {
  Changes out;
  if (fd_ < 0) {
    ::usleep(static_cast<useconds_t>(std::max<long long>(0, timeout.count()) * 1000));
    return out;
  }
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(std::max<long long>(0, timeout.count()))) <= 0) return out;
  alignas(inotify_event) char buf[16384];
  for (;;) {
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n <= 0) break;  // EAGAIN: all read
    std::lock_guard<std::mutex> lk(mu_);
    for (ssize_t at = 0; at < n;) {
      const auto* e = reinterpret_cast<const inotify_event*>(buf + at);
      if (e->mask & IN_Q_OVERFLOW) out.all = true;
      if (const auto it = ids_.find(e->wd); it != ids_.end() &&
          std::find(out.ids.begin(), out.ids.end(), it->second) == out.ids.end())
        out.ids.push_back(it->second);
      at += static_cast<ssize_t>(sizeof(inotify_event) + e->len);
    }
  }
  return out;
}

}  // namespace qdstar::server

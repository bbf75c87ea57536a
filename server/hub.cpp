// qdstar server: the hub that wakes watch streams (jobs.hpp, class Hub).
#include "jobs.hpp"

namespace qdstar::server {

void Hub::publish(const std::string& id, const v1::Progress* progress, const std::string& message) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    Entry& e = entries_[id];
    e.version = ++version_;
    if (progress) e.progress = *progress;
    if (!message.empty()) {
      e.messages.emplace_back(e.version, message);
      if (e.messages.size() > 64) e.messages.erase(e.messages.begin());
    }
  }
  cv_.notify_all();
}

std::uint64_t Hub::wait(std::uint64_t seen, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lk(mu_);
  cv_.wait_for(lk, timeout, [&] { return version_ > seen; });
  return version_;
}

std::uint64_t Hub::version() const { std::lock_guard<std::mutex> lk(mu_); return version_; }

std::uint64_t Hub::version(const std::string& id) const {
  std::lock_guard<std::mutex> lk(mu_);
  const auto it = entries_.find(id);
  return it == entries_.end() ? 0 : it->second.version;
}

std::optional<v1::Progress> Hub::progress(const std::string& id) const {
  std::lock_guard<std::mutex> lk(mu_);
  const auto it = entries_.find(id);
  return it == entries_.end() ? std::nullopt : it->second.progress;
}

std::vector<std::string> Hub::messages(const std::string& id, std::uint64_t& cursor) const {
  std::lock_guard<std::mutex> lk(mu_);
  std::vector<std::string> out;
  const auto it = entries_.find(id);
  if (it == entries_.end()) return out;
  for (const auto& [v, m] : it->second.messages)
    if (v > cursor) { out.push_back(m); cursor = v; }
  return out;
}

void Hub::retire(const std::string& id) {
  std::lock_guard<std::mutex> lk(mu_);
  retired_.push_back(id);
  while (retired_.size() > kRetained) {
    entries_.erase(retired_.front());
    retired_.pop_front();
  }
}

std::size_t Hub::size() const { std::lock_guard<std::mutex> lk(mu_); return entries_.size(); }

void Hub::wake_all() {
  { std::lock_guard<std::mutex> lk(mu_); ++version_; }
  cv_.notify_all();
}

}  // namespace qdstar::server

// qdstar server: the call rate and watch stream limits (see limits.hpp).
#include "limits.hpp"

#include <algorithm>
#include <cstdio>

namespace qdstar::server {
namespace {

std::string who_of(const std::string& user) { return user.empty() ? "the local operator" : "user " + user; }

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

RateLimiter::Bucket& RateLimiter::refilled(const std::string& key, std::chrono::steady_clock::time_point now) {
  // Keys idle long enough to have a full bucket again carry no state: the map holds the active ones.
  if (buckets_.size() > 4096)
    std::erase_if(buckets_, [&](const auto& e) { return e.second.tokens + rate_ * std::chrono::duration<double>(now - e.second.at).count() >= burst_; });
  auto [it, fresh] = buckets_.try_emplace(key, Bucket{burst_, now});
  Bucket& b = it->second;
  if (!fresh) b.tokens = std::min(burst_, b.tokens + rate_ * std::chrono::duration<double>(now - b.at).count());
  b.at = now;
  return b;
}

void RateLimiter::admit(const std::string& user) {
  if (!(rate_ > 0)) return;
  std::lock_guard<std::mutex> lk(mu_);
  Bucket& b = refilled(user, std::chrono::steady_clock::now());
  if (b.tokens < 1)
    throw ApiError{grpc::StatusCode::RESOURCE_EXHAUSTED,
                   who_of(user) + " made more than " + number(rate_) + " calls per second (bursts of " + number(burst_) +
                       "; the limit of qdstard serve --max-calls-per-second): retry after a pause"};
  b.tokens -= 1;
}

bool RateLimiter::has_room(const std::string& key) {
  if (!(rate_ > 0)) return true;
  std::lock_guard<std::mutex> lk(mu_);
  return refilled(key, std::chrono::steady_clock::now()).tokens >= 1;
}

void RateLimiter::charge(const std::string& key) {
  if (!(rate_ > 0)) return;
  std::lock_guard<std::mutex> lk(mu_);
  Bucket& b = refilled(key, std::chrono::steady_clock::now());
  b.tokens = std::max(0.0, b.tokens - 1);
}

std::string peer_host(std::string_view peer) {
  for (const std::string_view scheme : {"ipv4:", "ipv6:"})
    if (peer.starts_with(scheme)) {
      peer.remove_prefix(scheme.size());
      const auto colon = peer.rfind(':');
      const auto bracket = peer.rfind(']');
      if (colon != std::string_view::npos && (bracket == std::string_view::npos || colon > bracket)) peer = peer.substr(0, colon);
      return std::string(peer);
    }
  return std::string(peer);
}

void StreamSlots::take(const std::string& user) {
  std::lock_guard<std::mutex> lk(mu_);
  int& mine = open_[user];
  if (per_user_ > 0 && mine >= per_user_) {
    if (mine == 0) open_.erase(user);
    throw ApiError{grpc::StatusCode::RESOURCE_EXHAUSTED,
                   who_of(user) + " has " + std::to_string(mine) + " watch streams open, the limit per user (qdstard serve --max-watches-per-user " +
                       std::to_string(per_user_) + "): close one first"};
  }
  if (total_ > 0 && all_ >= total_) {
    if (mine == 0) open_.erase(user);
    throw ApiError{grpc::StatusCode::RESOURCE_EXHAUSTED,
                   "the server has " + std::to_string(all_) + " watch streams open, its limit (qdstard serve --max-watches " +
                       std::to_string(total_) + "): retry later"};
  }
  ++mine;
  ++all_;
}

void StreamSlots::release(const std::string& user) {
  std::lock_guard<std::mutex> lk(mu_);
  const auto it = open_.find(user);
  if (it == open_.end()) return;
  if (--it->second <= 0) open_.erase(it);
  --all_;
}

int StreamSlots::open() const {
  std::lock_guard<std::mutex> lk(mu_);
  return all_;
}

}  // namespace qdstar::server

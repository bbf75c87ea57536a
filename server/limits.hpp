// qdstar server: limits per user that live in memory (the store enforces the job counts, store.hpp):
// a call rate per user (a token bucket), and the number of open watch streams per user and in all.
// Each refusal is an ApiError RESOURCE_EXHAUSTED that names the limit and its serve option.
#pragma once
#include <chrono>
#include <map>
#include <mutex>
#include <string>
#include <string_view>

#include "jobs.hpp"

namespace qdstar::server {

/// The client's address without its port, from gRPC's peer string: "ipv4:10.0.0.7:51234" ->
/// "10.0.0.7", "ipv6:[::1]:5000" -> "[::1]", "unix:/run/q.sock" -> "unix:/run/q.sock".
std::string peer_host(std::string_view peer);

/// Calls per second per user: a bucket of `burst` calls that refills at `rate` per second.
class RateLimiter {
 public:
  /// rate <= 0: no limit.
  explicit RateLimiter(double rate) : rate_(rate), burst_(rate > 0 ? std::max(10.0, 2 * rate) : 0) {}
  /// Admit one call of `user`, or throw RESOURCE_EXHAUSTED naming the limit.
  void admit(const std::string& user);
  /// Whether the bucket of `key` holds a call now (nothing is taken).
  bool has_room(const std::string& key);
  /// Take one call from the bucket of `key` (down to none; never throws).
  void charge(const std::string& key);

 private:
  struct Bucket {
    double tokens = 0;
    std::chrono::steady_clock::time_point at;
  };
  /// The bucket of `key`, refilled up to now; under mu_.
  Bucket& refilled(const std::string& key, std::chrono::steady_clock::time_point now);
  double rate_, burst_;
  std::mutex mu_;
  std::map<std::string, Bucket> buckets_;
};

/// Open watch streams, per user and in all.
class StreamSlots {
 public:
  StreamSlots(int per_user, int total) : per_user_(per_user), total_(total) {}
  /// One open stream of `user`: take() or throw RESOURCE_EXHAUSTED naming the limit; give it back
  /// with release() once (the Slot below does both).
  void take(const std::string& user);
  void release(const std::string& user);
  int open() const;  ///< streams open now

  /// A slot held for the lifetime of a stream.
  class Slot {
   public:
    Slot(StreamSlots& s, std::string user) : s_(&s), user_(std::move(user)) { s_->take(user_); }
    ~Slot() { if (s_) s_->release(user_); }
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;

   private:
    StreamSlots* s_;
    std::string user_;
  };

 private:
  int per_user_, total_;
  mutable std::mutex mu_;
  std::map<std::string, int> open_;
  int all_ = 0;
};

}  // namespace qdstar::server

// qdstar server: limits per user that live in memory (the store enforces the job counts, store.hpp):
// a call rate per user (a token bucket), and the number of open watch streams per user and in all.
// Each refusal is an ApiError RESOURCE_EXHAUSTED that names the limit and its serve option.
#pragma once
#include <chrono>
#include <map>
#include <mutex>
#include <string>

#include "jobs.hpp"

namespace qdstar::server {

/// Calls per second per user: a bucket of `burst` calls that refills at `rate` per second.
class RateLimiter {
 public:
  /// rate <= 0: no limit.
  explicit RateLimiter(double rate) : rate_(rate), burst_(rate > 0 ? std::max(10.0, 2 * rate) : 0) {}
  /// Admit one call of `user`, or throw RESOURCE_EXHAUSTED naming the limit.
  void admit(const std::string& user);

 private:
  struct Bucket {
    double tokens = 0;
    std::chrono::steady_clock::time_point at;
  };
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

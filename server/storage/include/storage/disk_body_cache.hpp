// qdstar storage: the settled-body cache kept on disk as well as in memory, so that bodies settled
// by one qdstard survive a restart. DIR/<sha256 hex of the key>.h5 holds one body as a checkpoint
// file (checkpoint_io.hpp, driver "body/1") with strings["key"] = the full key.
#pragma once
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>

#include "sim/bodies.hpp"
#include "storage/snapshot_writer.hpp"

namespace qdstar::storage {

class DiskBodyCache : public sim::BodyCache {
 public:
  /// `dir` is created if missing (throws std::runtime_error naming it when it cannot be).
  /// `provenance` goes into every file written.
  explicit DiskBodyCache(std::filesystem::path dir, Provenance provenance = {});

  /// Memory first, then DIR/<sha256(key)>.h5 (kept in memory once read). A file that cannot be
  /// read, is not a body, or holds another key is a miss (nullptr), recorded in last_error().
  std::shared_ptr<const sim::SettledBody> find(const std::string& key) override;

  /// Keep `body` in memory, then write its file atomically. A write failure keeps the in-memory
  /// body and is recorded in last_error() (nothing is thrown: a run must not fail for its cache).
  void store(const std::string& key, std::shared_ptr<const sim::SettledBody> body) override;

  /// The latest disk failure (read or write) as text naming the file; "" when none yet.
  std::string last_error() const;

  /// The file that holds (or would hold) `key`.
  std::filesystem::path file_for(const std::string& key) const;
  const std::filesystem::path& dir() const { return dir_; }

 private:
  void set_error(std::string e);

  std::filesystem::path dir_;
  Provenance provenance_;
  mutable std::mutex error_mu_;  ///< guards last_error_
  std::string last_error_;
};

}  // namespace qdstar::storage

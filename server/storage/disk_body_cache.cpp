// qdstar storage: DiskBodyCache, the in-memory body cache backed by one checkpoint file per body.
#include "storage/disk_body_cache.hpp"

#include <exception>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "storage/checkpoint_io.hpp"
#include "storage/sha256.hpp"

namespace qdstar::storage {

DiskBodyCache::DiskBodyCache(std::filesystem::path dir, Provenance provenance)
    : dir_(std::move(dir)), provenance_(std::move(provenance)) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_)) {
    throw std::runtime_error("body cache directory " + dir_.string() + ": " +
                             (ec ? ec.message() : std::string("not a directory")));
  }
}

std::filesystem::path DiskBodyCache::file_for(const std::string& key) const {
  return dir_ / (sha256_hex(key) + ".h5");
}

std::shared_ptr<const sim::SettledBody> DiskBodyCache::find(const std::string& key) {
  if (auto b = BodyCache::find(key)) return b;
  const auto file = file_for(key);
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return nullptr;  // a plain miss
  try {
    const sim::Checkpoint cp = read_checkpoint_hdf5(file);
    const auto it = cp.strings.find("key");
    if (it == cp.strings.end() || it->second != key) {
      set_error("body cache file " + file.string() + " holds another key");
      return nullptr;
    }
    auto body = std::make_shared<const sim::SettledBody>(sim::body_from_checkpoint(cp));
    BodyCache::store(key, body);
    return body;
  } catch (const std::exception& e) {
    set_error("body cache file " + file.string() + ": " + e.what());
    return nullptr;
  }
}

void DiskBodyCache::store(const std::string& key, std::shared_ptr<const sim::SettledBody> body) {
  BodyCache::store(key, body);
  if (!body) {
    set_error("body cache: no body given for key " + key + " (nothing written)");
    return;
  }
  try {
    sim::Checkpoint cp = sim::to_checkpoint(*body);
    cp.strings["key"] = key;
    write_checkpoint_hdf5(file_for(key), cp, provenance_);
  } catch (const std::exception& e) {
    set_error(std::string("body cache: ") + e.what());
  }
}

std::string DiskBodyCache::last_error() const {
  std::lock_guard lk(error_mu_);
  return last_error_;
}

void DiskBodyCache::set_error(std::string e) {
  std::lock_guard lk(error_mu_);
  last_error_ = std::move(e);
}

}  // namespace qdstar::storage

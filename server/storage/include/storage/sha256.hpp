// qdstar storage: SHA-256 (FIPS 180-4), self-contained, for scene hashes, body-cache file names and
// the checksums of snapshot files.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace qdstar::storage {

/// Incremental SHA-256: update() any number of times, then digest() once.
class Sha256 {
 public:
  Sha256();
  void update(std::string_view data);
  /// The 32-byte digest; the object must not be updated afterwards.
  std::array<std::uint8_t, 32> digest();

 private:
  void block(const std::uint8_t* p);

  std::array<std::uint32_t, 8> h_;      ///< chaining state
  std::array<std::uint8_t, 64> buf_{};  ///< partial block
  std::size_t buffered_ = 0;            ///< bytes in buf_
  std::uint64_t length_ = 0;            ///< message length so far, bytes
};

/// A digest as 64 lower-case hex digits.
std::string hex(const std::array<std::uint8_t, 32>& digest);
/// SHA-256 of `data` as 64 lower-case hex digits.
std::string sha256_hex(std::string_view data);
/// SHA-256 of a file's bytes (hex), and its size in bytes. Throws std::runtime_error naming the file.
std::string sha256_file_hex(const std::filesystem::path& path, std::int64_t& size);

}  // namespace qdstar::storage

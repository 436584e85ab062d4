// SHA-256 (FIPS 180-4) of byte strings and files, for the input hashes of provenance records.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace dnd {

// Incremental SHA-256.
class Sha256 {
 public:
  // Starts a new digest.
  Sha256();
  // Adds `size` bytes at `data` to the digest.
  void Update(const void* data, size_t size);
  // Finishes the digest and returns it as 64 lower-case hex characters.
  std::string HexDigest();

 private:
  void Transform(const uint8_t* block);
  uint32_t state_[8];
  uint8_t buffer_[64];
  uint64_t total_bytes_ = 0;
  size_t buffer_size_ = 0;
};

// Returns the hex SHA-256 of `bytes`.
std::string Sha256Hex(const std::string& bytes);

// Returns the hex SHA-256 of a file's contents; throws dnd::Error naming the file.
std::string Sha256File(const std::filesystem::path& path);

}  // namespace dnd

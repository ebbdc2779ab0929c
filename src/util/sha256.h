// SHA-256 (FIPS 180-4) of bytes and of files, as lowercase hex: the farm's content hashes of
// a scene and the files it references, and the checksums of its parts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "util/result.h"

namespace whitted {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, size_t size);
  std::string hex();  // finishes the hash (no further update)

 private:
  void block(const uint8_t* p);
  uint32_t h_[8];
  uint8_t buf_[64];
  size_t used_ = 0;
  uint64_t bytes_ = 0;
};

std::string sha256Hex(const std::string& bytes);
// The file's hash, or an error naming it (missing, unreadable).
Result<std::string> sha256File(const std::string& path);

}  // namespace whitted

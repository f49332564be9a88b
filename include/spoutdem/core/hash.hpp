// SHA-256 (through OpenSSL's libcrypto) for manifest identity and checkpoint checksums.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace spoutdem {

/// Incremental SHA-256; hex() gives the lowercase hex digest.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const void* data, std::size_t bytes);
  void update(std::string_view s) { update(s.data(), s.size()); }
  std::string hex();

 private:
  void* ctx_;
};

std::string sha256_hex(std::string_view data);

}  // namespace spoutdem

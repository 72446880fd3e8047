// net/hmac.hpp: HMAC-SHA256 over a pre-shared key (OpenSSL's EVP_MAC), for authenticating link packets.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

// OpenSSL's MAC context, opaque here
struct evp_mac_ctx_st;

namespace prescient::net {

// bytes of an HMAC-SHA256 tag
inline constexpr std::size_t kHmacBytes = 32;

// a pre-shared key and the OpenSSL context that computes HMAC-SHA256 with it. The key is set once (the context is
// re-initialised per message with the same key, no key schedule per packet). Not thread-safe: one per thread.
// Move-only. OpenSSL 3.0 allocates twice per tag (it copies its digest contexts; measured in allocation_test):
// authenticate and verify on a receiver thread, not in a control tick.
class HmacKey {
 public:
  // a key of at least one byte; throws std::invalid_argument when empty, std::runtime_error when OpenSSL fails
  explicit HmacKey(std::span<const std::uint8_t> key);
  explicit HmacKey(std::string_view key);
  ~HmacKey();
  HmacKey(HmacKey&& other) noexcept;
  HmacKey& operator=(HmacKey&& other) noexcept;
  HmacKey(const HmacKey&) = delete;
  HmacKey& operator=(const HmacKey&) = delete;

  // [out] tag = HMAC-SHA256(key, message)
  void compute(std::span<const std::uint8_t> message, std::span<std::uint8_t, kHmacBytes> tag);
  // the tag of message equals `tag` (compared in constant time)
  bool verify(std::span<const std::uint8_t> message, std::span<const std::uint8_t, kHmacBytes> tag);

 private:
  evp_mac_ctx_st* ctx_ = nullptr;
};

// a key read from a file (its bytes as they are, trailing newlines removed); throws core::InputError naming the
// file when it is missing or empty
HmacKey load_hmac_key(const std::string& path);
// the key bytes of such a file (for a process that needs one HmacKey per thread), with the same checks
std::vector<std::uint8_t> read_hmac_key_bytes(const std::string& path);

}  // namespace prescient::net

// net/hmac.cpp: HMAC-SHA256 through OpenSSL 3's EVP_MAC, one context per key re-initialised per message.
#include "prescient/net/hmac.hpp"

#include <openssl/core_names.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/params.h>

#include <fstream>
#include <iterator>
#include <stdexcept>
#include <utility>
#include <vector>

#include "prescient/core/error.hpp"

namespace prescient::net {

namespace {

[[noreturn]] void throw_openssl(const char* what) { throw std::runtime_error(std::string("hmac: OpenSSL ") + what); }

}  // namespace

HmacKey::HmacKey(std::span<const std::uint8_t> key) {
  if (key.empty()) throw std::invalid_argument("hmac: the key is empty");
  EVP_MAC* mac = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
  if (mac == nullptr) throw_openssl("has no HMAC");
  ctx_ = EVP_MAC_CTX_new(mac);
  EVP_MAC_free(mac);  // the context holds its own reference
  if (ctx_ == nullptr) throw_openssl("could not make an HMAC context");
  char digest[] = "SHA256";
  const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest, 0),
                               OSSL_PARAM_construct_end()};
  if (EVP_MAC_init(ctx_, key.data(), key.size(), params) != 1) {
    EVP_MAC_CTX_free(ctx_);
    ctx_ = nullptr;
    throw_openssl("could not set the HMAC-SHA256 key");
  }
}

HmacKey::HmacKey(std::string_view key)
    : HmacKey(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(key.data()), key.size())) {}

HmacKey::~HmacKey() { EVP_MAC_CTX_free(ctx_); }

HmacKey::HmacKey(HmacKey&& other) noexcept : ctx_(std::exchange(other.ctx_, nullptr)) {}

HmacKey& HmacKey::operator=(HmacKey&& other) noexcept {
  if (this != &other) {
    EVP_MAC_CTX_free(ctx_);
    ctx_ = std::exchange(other.ctx_, nullptr);
  }
  return *this;
}

void HmacKey::compute(std::span<const std::uint8_t> message, std::span<std::uint8_t, kHmacBytes> tag) {
  if (ctx_ == nullptr) throw std::logic_error("hmac: use of a moved-from key");
  std::size_t written = 0;
  // a null key re-initialises the context with the key already set (OpenSSL 3 HMAC provider)
  if (EVP_MAC_init(ctx_, nullptr, 0, nullptr) != 1 || EVP_MAC_update(ctx_, message.data(), message.size()) != 1 ||
      EVP_MAC_final(ctx_, tag.data(), &written, tag.size()) != 1 || written != kHmacBytes) {
    throw_openssl("HMAC-SHA256 failed");
  }
}

bool HmacKey::verify(std::span<const std::uint8_t> message, std::span<const std::uint8_t, kHmacBytes> tag) {
  std::array<std::uint8_t, kHmacBytes> expected{};
  compute(message, expected);
  return CRYPTO_memcmp(expected.data(), tag.data(), kHmacBytes) == 0;
}

std::vector<std::uint8_t> read_hmac_key_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path, "cannot open the key file");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!bytes.empty() && (bytes.back() == '\n' || bytes.back() == '\r')) bytes.pop_back();
  if (bytes.empty()) throw core::InputError(path, "the key file is empty");
  return bytes;
}

HmacKey load_hmac_key(const std::string& path) {
  const std::vector<std::uint8_t> bytes = read_hmac_key_bytes(path);
  return HmacKey(std::span<const std::uint8_t>(bytes));
}

}  // namespace prescient::net

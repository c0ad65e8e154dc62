#include "replanbench/common/hash.h"

#include <openssl/evp.h>

#include "replanbench/common/check.h"

namespace replanbench {

namespace {

std::string Hex(const unsigned char* digest, unsigned int len) {
  static const char* kHex = "0123456789abcdef";
  std::string out;
  out.reserve(len * 2);
  for (unsigned int i = 0; i < len; ++i) {
    out += kHex[digest[i] >> 4];
    out += kHex[digest[i] & 15];
  }
  return out;
}

std::string Sha256(const unsigned char* data, std::size_t size) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  RB_CHECK(EVP_Digest(data, size, digest, &len, EVP_sha256(), nullptr) == 1);
  return Hex(digest, len);
}

}  // namespace

std::string Sha256Hex(std::string_view bytes) {
  return Sha256(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
}

std::string Sha256Hex(const std::vector<std::uint8_t>& bytes) {
  return Sha256(bytes.data(), bytes.size());
}

std::string Sha256Hex(std::initializer_list<std::string_view> parts) {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  RB_CHECK(ctx != nullptr);
  RB_CHECK(EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) == 1);
  for (std::string_view p : parts) RB_CHECK(EVP_DigestUpdate(ctx, p.data(), p.size()) == 1);
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  RB_CHECK(EVP_DigestFinal_ex(ctx, digest, &len) == 1);
  EVP_MD_CTX_free(ctx);
  return Hex(digest, len);
}

std::string Base64Encode(const std::vector<std::uint8_t>& bytes) {
  std::string out(4 * ((bytes.size() + 2) / 3), '\0');
  const int n = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()), bytes.data(),
                                static_cast<int>(bytes.size()));
  out.resize(static_cast<std::size_t>(n));
  return out;
}

std::vector<std::uint8_t> Base64Decode(std::string_view text) {
  std::vector<std::uint8_t> out(3 * ((text.size() + 3) / 4));
  const int n = EVP_DecodeBlock(out.data(), reinterpret_cast<const unsigned char*>(text.data()),
                                static_cast<int>(text.size()));
  if (n < 0) return {};
  // EVP_DecodeBlock counts padding bytes as output: remove them
  std::size_t len = static_cast<std::size_t>(n);
  if (!text.empty() && text.back() == '=') --len;
  if (text.size() > 1 && text[text.size() - 2] == '=') --len;
  out.resize(len);
  return out;
}

}  // namespace replanbench

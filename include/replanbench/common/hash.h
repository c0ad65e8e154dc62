// SHA-256 (OpenSSL) and base64, for cassette keys, prompt hashes and content-addressed images.
//
// Pure functions, thread-safe. Errors: none thrown; OpenSSL failing to digest is a broken
// invariant (RB_CHECK); Base64Decode returns an empty vector for text that is not base64.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

namespace replanbench {

// Lower-case hex SHA-256 of the bytes.
std::string Sha256Hex(std::string_view bytes);
std::string Sha256Hex(const std::vector<std::uint8_t>& bytes);
// Of the parts one after another (no copy into one buffer).
std::string Sha256Hex(std::initializer_list<std::string_view> parts);

std::string Base64Encode(const std::vector<std::uint8_t>& bytes);
std::vector<std::uint8_t> Base64Decode(std::string_view text);

}  // namespace replanbench

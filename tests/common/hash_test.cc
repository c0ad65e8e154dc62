#include "replanbench/common/hash.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace replanbench {
namespace {

TEST(HashTest, Sha256OfKnownVectors) {
  // FIPS 180-2 test vectors
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::vector<std::uint8_t> bytes = {'a', 'b', 'c'};
  EXPECT_EQ(Sha256Hex(bytes), Sha256Hex("abc"));
}

TEST(HashTest, Base64OfKnownVectors) {
  // RFC 4648 section 10, with the padding cases
  auto enc = [](const std::string& s) {
    return Base64Encode(std::vector<std::uint8_t>(s.begin(), s.end()));
  };
  EXPECT_EQ(enc(""), "");
  EXPECT_EQ(enc("f"), "Zg==");
  EXPECT_EQ(enc("fo"), "Zm8=");
  EXPECT_EQ(enc("foo"), "Zm9v");
  EXPECT_EQ(enc("foobar"), "Zm9vYmFy");
}

TEST(HashTest, Base64RoundTripsEveryByte) {
  std::vector<std::uint8_t> all;
  for (int i = 0; i < 256; ++i) all.push_back(static_cast<std::uint8_t>(i));
  for (std::size_t n : {0u, 1u, 2u, 3u, 255u, 256u}) {
    const std::vector<std::uint8_t> v(all.begin(), all.begin() + n);
    EXPECT_EQ(Base64Decode(Base64Encode(v)), v) << n;
  }
}

}  // namespace
}  // namespace replanbench

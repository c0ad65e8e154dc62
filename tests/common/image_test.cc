#include "replanbench/common/image.h"

#include <gtest/gtest.h>

#include "replanbench/common/hash.h"

namespace replanbench {
namespace {

TEST(ImageTest, PngRoundTripKeepsPixelsAndHash) {
  Image img(17, 9, 3);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = std::uint8_t(i * 31);
  const auto png = EncodePng(img);
  auto back = DecodePng(png);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->width, 17);
  EXPECT_EQ(back->height, 9);
  EXPECT_EQ(back->pixels, img.pixels);
  EXPECT_EQ(PixelHash(*back), PixelHash(img));
  EXPECT_GT(GreyStdDev(img), 10.0);
}

TEST(ImageTest, GarbageIsAnErrorNotACrash) {
  std::vector<std::uint8_t> junk = {1, 2, 3, 4, 5};
  EXPECT_FALSE(DecodePng(junk).has_value());
}

TEST(HashTest, KnownVectors) {
  EXPECT_EQ(Sha256Hex(std::string_view("abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::vector<std::uint8_t> bytes = {'h', 'e', 'l', 'l', 'o', '!'};
  EXPECT_EQ(Base64Encode(bytes), "aGVsbG8h");
  EXPECT_EQ(Base64Decode("aGVsbG8h"), bytes);
  EXPECT_EQ(Base64Decode("aGk="), (std::vector<std::uint8_t>{'h', 'i'}));
}

}  // namespace
}  // namespace replanbench

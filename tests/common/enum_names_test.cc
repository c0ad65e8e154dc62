#include "replanbench/common/enum_names.h"

#include <gtest/gtest.h>

namespace replanbench {
namespace {

enum class Colour { kRed, kGreen, kBlue };

constexpr auto kColourNames = std::to_array<EnumName<Colour>>(
    {{Colour::kRed, "red"}, {Colour::kGreen, "green"}, {Colour::kBlue, "blue"}});
static_assert(CoversEnum(kColourNames));
static_assert(NameOf(kColourNames, Colour::kGreen) == std::string_view("green"));
static_assert(ParseName(kColourNames, "blue") == Colour::kBlue);
static_assert(!ParseName(kColourNames, "Blue").has_value());

// tables CoversEnum must refuse
constexpr auto kMissing =
    std::to_array<EnumName<Colour>>({{Colour::kRed, "red"}, {Colour::kGreen, "green"}});
constexpr auto kRepeatedValue = std::to_array<EnumName<Colour>>(
    {{Colour::kRed, "red"}, {Colour::kRed, "rouge"}, {Colour::kBlue, "blue"}});
constexpr auto kRepeatedName = std::to_array<EnumName<Colour>>(
    {{Colour::kRed, "red"}, {Colour::kGreen, "red"}, {Colour::kBlue, "blue"}});
static_assert(!CoversEnum(kRepeatedValue));
static_assert(!CoversEnum(kRepeatedName));

TEST(EnumNamesTest, NamesRoundTrip) {
  for (Colour c : {Colour::kRed, Colour::kGreen, Colour::kBlue}) {
    const std::optional<Colour> back = ParseName(kColourNames, NameOf(kColourNames, c));
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(*back, c);
  }
}

TEST(EnumNamesTest, UnknownValueAndName) {
  EXPECT_STREQ(NameOf(kColourNames, static_cast<Colour>(7)), "?");
  EXPECT_STREQ(NameOf(kColourNames, static_cast<Colour>(7), "unknown"), "unknown");
  EXPECT_FALSE(ParseName(kColourNames, "").has_value());
  EXPECT_FALSE(ParseName(kColourNames, "red ").has_value());
}

TEST(EnumNamesTest, CoversEnumNeedsDenseValues) {
  // the table cannot know the enum's size: leaving out the last enumerator passes (the
  // round-trip tests of each enum catch it), a gap does not
  EXPECT_TRUE(CoversEnum(kMissing));
  constexpr auto gap =
      std::to_array<EnumName<Colour>>({{Colour::kRed, "red"}, {Colour::kBlue, "blue"}});
  EXPECT_FALSE(CoversEnum(gap));
}

TEST(EnumNamesTest, ParseNameOrThrowNamesWhatWasExpected) {
  EXPECT_EQ(ParseNameOrThrow(kColourNames, "blue", "--colour"), Colour::kBlue);
  try {
    ParseNameOrThrow(kColourNames, "purple", "grid.json: at colour");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "grid.json: at colour: expected one of \"red\", \"green\", \"blue\", "
                 "found \"purple\"");
  }
  EXPECT_EQ(ExpectedNames(kColourNames), "one of \"red\", \"green\", \"blue\"");
}

}  // namespace
}  // namespace replanbench

#include "replanbench/common/json_strict.h"

#include <gtest/gtest.h>

namespace replanbench {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(JsonStrictTest, ReadsTypedValues) {
  auto j = ParseJson(R"({"a": "x", "b": 2.5, "c": 3, "d": true, "e": [1, 2]})", "mem");
  JsonReader r(j, "mem");
  EXPECT_EQ(r.String("a"), "x");
  EXPECT_DOUBLE_EQ(r.Number("b"), 2.5);
  EXPECT_EQ(r.Int("c"), 3);
  EXPECT_TRUE(r.Bool("d"));
  EXPECT_EQ(r.Numbers("e").size(), 2u);
  EXPECT_EQ(r.Number("missing", 7.0), 7.0);
  r.Finish();
}

TEST(JsonStrictTest, UnknownKeyNamesFileAndPath) {
  auto j = ParseJson(R"({"inner": {"known": 1, "typo": 2}})", "cfg.json");
  JsonReader r(j, "cfg.json");
  JsonReader inner = r.Object("inner");
  inner.Int("known");
  const std::string msg = ErrorOf([&] { inner.Finish(); });
  EXPECT_NE(msg.find("cfg.json"), std::string::npos) << msg;
  EXPECT_NE(msg.find("$.inner.typo"), std::string::npos) << msg;
}

TEST(JsonStrictTest, WrongTypeSaysExpectedAndFound) {
  auto j = ParseJson(R"({"steps": [{"axis": 3}]})", "s.json");
  JsonReader r(j, "s.json");
  auto steps = r.Objects("steps");
  const std::string msg = ErrorOf([&] { steps[0].String("axis"); });
  EXPECT_NE(msg.find("$.steps[0].axis"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected a string"), std::string::npos) << msg;
  EXPECT_NE(msg.find("found a number 3"), std::string::npos) << msg;
}

TEST(JsonStrictTest, MissingKeyAndEnum) {
  auto j = ParseJson(R"({"arm": "middle"})", "s.json");
  JsonReader r(j, "s.json");
  EXPECT_NE(ErrorOf([&] { r.String("task"); }).find("missing"), std::string::npos);
  const std::string msg = ErrorOf([&] { r.Enum("arm", {"left", "right"}); });
  EXPECT_NE(msg.find("\"left\""), std::string::npos) << msg;
  EXPECT_NE(msg.find("\"middle\""), std::string::npos) << msg;
}

TEST(JsonStrictTest, SyntaxErrorGivesLineAndColumn) {
  const std::string msg = ErrorOf([] { ParseJson("{\n  \"a\": 1,\n  oops\n}", "bad.json"); });
  EXPECT_NE(msg.find("bad.json:3:"), std::string::npos) << msg;
}

}  // namespace
}  // namespace replanbench

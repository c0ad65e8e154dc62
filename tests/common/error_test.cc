#include "replanbench/common/error.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace replanbench {
namespace {

TEST(ErrorTest, AtNamesFilePathExpectedAndFound) {
  const InputError e = InputError::At("scenarios/t.json", "$.steps[2].axis", "\"x\"", "\"y\"");
  EXPECT_STREQ(e.what(), "scenarios/t.json: at $.steps[2].axis: expected \"x\", found \"y\"");
}

TEST(ErrorTest, EveryCodeHasItsOwnName) {
  std::set<std::string> names;
  for (int c = 0; c <= static_cast<int>(ErrorCode::kInternal); ++c) {
    const std::string name = ErrorCodeName(static_cast<ErrorCode>(c));
    EXPECT_NE(name, "unknown") << c;
    names.insert(name);
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(ErrorCode::kInternal) + 1);
  EXPECT_STREQ(ErrorCodeName(static_cast<ErrorCode>(99)), "unknown");
}

TEST(ErrorTest, OnlyTransientFailuresAreRetryable) {
  for (ErrorCode c : {ErrorCode::kTimeout, ErrorCode::kTransport, ErrorCode::kRateLimited}) {
    EXPECT_TRUE((Error{c, ""}).Retryable()) << ErrorCodeName(c);
  }
  for (ErrorCode c :
       {ErrorCode::kNoSolution, ErrorCode::kHttpStatus, ErrorCode::kParse, ErrorCode::kInvalid,
        ErrorCode::kNotFound, ErrorCode::kIo, ErrorCode::kInternal}) {
    EXPECT_FALSE((Error{c, ""}).Retryable()) << ErrorCodeName(c);
  }
}

TEST(ErrorTest, ResultCarriesTheCodeAndMessage) {
  const Result<int> r = MakeError(ErrorCode::kIo, "disk full");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  EXPECT_EQ(r.error().ToString(), "io: disk full");
}

TEST(ErrorTest, TheThreeKindsAreDistinctTypes) {
  // the episode runner catches SimError and StoreError apart; main maps each to its exit code
  auto kind = [](auto thrower) {
    try {
      thrower();
    } catch (const InputError&) {
      return 2;
    } catch (const SimError&) {
      return 3;
    } catch (const StoreError&) {
      return 4;
    } catch (...) {
      return 1;
    }
    return 0;
  };
  EXPECT_EQ(kind([] { throw InputError("x"); }), 2);
  EXPECT_EQ(kind([] { throw SimError("x"); }), 3);
  EXPECT_EQ(kind([] { throw StoreError("x"); }), 4);
  EXPECT_EQ(kind([] { throw std::runtime_error("x"); }), 1);
}

}  // namespace
}  // namespace replanbench

// The names of the store's enums: every value has one, and every name parses back.
#include "replanbench/store/records.h"

#include <gtest/gtest.h>

#include "replanbench/common/error.h"

namespace replanbench::store {
namespace {

template <class E>
void ExpectRoundTrip(const std::vector<E>& values, const char* (*name)(E),
                     std::optional<E> (*parse)(std::string_view)) {
  for (E v : values) {
    EXPECT_STRNE(name(v), "?") << static_cast<int>(v);
    const std::optional<E> back = parse(name(v));
    ASSERT_TRUE(back.has_value()) << name(v);
    EXPECT_EQ(*back, v) << name(v);
  }
  EXPECT_FALSE(parse("no such name").has_value());
}

TEST(RecordsTest, EveryEnumValueHasANameThatParsesBack) {
  ExpectRoundTrip<CorrectionMode>({CorrectionMode::kNone, CorrectionMode::kInternal,
                                   CorrectionMode::kExternal, CorrectionMode::kFull},
                                  &CorrectionModeName, &ParseCorrectionMode);
  ExpectRoundTrip<Outcome>(
      {Outcome::kSuccess, Outcome::kSelectionFailure, Outcome::kExecutionFailure,
       Outcome::kInfraError, Outcome::kNotReached, Outcome::kUnexecutable},
      &OutcomeName, &ParseOutcome);
  ExpectRoundTrip<InternalVerdict>(
      {InternalVerdict::kNotRun, InternalVerdict::kAccept, InternalVerdict::kRejectFormat,
       InternalVerdict::kRejectConsistency, InternalVerdict::kError},
      &InternalVerdictName, &ParseInternalVerdict);
  ExpectRoundTrip<ExternalVerdict>({ExternalVerdict::kNotRun, ExternalVerdict::kYes,
                                    ExternalVerdict::kNo, ExternalVerdict::kError},
                                   &ExternalVerdictName, &ParseExternalVerdict);
}

TEST(RecordsTest, TheStoredNamesAreTheSchemaDocuments) {
  // these names are written into run.sqlite (docs/results-schema.md): they must not change
  EXPECT_STREQ(CorrectionModeName(CorrectionMode::kExternal), "external");
  EXPECT_STREQ(OutcomeName(Outcome::kNotReached), "NotReached");
  EXPECT_STREQ(InternalVerdictName(InternalVerdict::kRejectConsistency), "reject");
  EXPECT_STREQ(ExternalVerdictName(ExternalVerdict::kNo), "no");
}

TEST(RecordsTest, ParseCorrectionModeOrThrowNamesWhatWasExpected) {
  EXPECT_EQ(ParseCorrectionModeOrThrow("full", "x"), CorrectionMode::kFull);
  try {
    ParseCorrectionModeOrThrow("both", "grid.json: at $.corrections[1]");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "grid.json: at $.corrections[1]: expected one of \"none\", \"internal\", "
                 "\"external\", \"full\", found \"both\"");
  }
}

}  // namespace
}  // namespace replanbench::store

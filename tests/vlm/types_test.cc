// The names of the vlm module's enums come from one table each: every value has one, and the
// names that parse back do.
#include "replanbench/vlm/types.h"

#include <gtest/gtest.h>

#include "replanbench/vlm/answer.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"

namespace replanbench::vlm {
namespace {

TEST(TypesTest, RolesAndRecordModesRoundTrip) {
  for (Role r : {Role::kSelectFixation, Role::kSelectTools, Role::kInternal, Role::kExternal}) {
    EXPECT_EQ(ParseRole(RoleName(r)), r) << RoleName(r);
    EXPECT_STRNE(AnswerSchemaName(r), "answer");
  }
  for (RecordMode m :
       {RecordMode::kNone, RecordMode::kOnce, RecordMode::kNewEpisodes, RecordMode::kAll}) {
    EXPECT_EQ(ParseRecordMode(RecordModeName(m)), m) << RecordModeName(m);
  }
  EXPECT_EQ(ParseRecordMode("replay"), std::nullopt);
  EXPECT_EQ(ParseRole("selector"), std::nullopt);
}

TEST(TypesTest, ProvidersAndApisRoundTrip) {
  for (Provider p : {Provider::kOpenAi, Provider::kVllm, Provider::kOllama, Provider::kLlamaCpp,
                     Provider::kLmStudio, Provider::kSynthetic}) {
    EXPECT_EQ(ParseProvider(ProviderName(p)), p) << ProviderName(p);
  }
  EXPECT_FALSE(ParseProvider("anthropic").has_value());
  EXPECT_EQ(ParseApi(ApiName(Api::kResponses)), Api::kResponses);
  EXPECT_EQ(ParseApi("chat"), Api::kChat);
}

TEST(TypesTest, NamesAreTheWireAndRecordedNames) {
  EXPECT_STREQ(VerdictName(Verdict::kNone), "");
  EXPECT_STREQ(VerdictName(Verdict::kYes), "YES");
  EXPECT_STREQ(OutcomeName(Outcome::kInvalidIds), "invalid_ids");
  EXPECT_STREQ(OutcomeName(Outcome::kContentFilter), "content_filter");
  EXPECT_STREQ(AnswerSchemaName(Role::kExternal), "external_verdict");
  EXPECT_STREQ(ProviderName(Provider::kLlamaCpp), "llamacpp");
}

}  // namespace
}  // namespace replanbench::vlm

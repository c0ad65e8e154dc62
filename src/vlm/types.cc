#include "replanbench/vlm/types.h"

#include "replanbench/common/enum_names.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"

namespace replanbench::vlm {

namespace {

constexpr auto kRoleNames = std::to_array<EnumName<Role>>({
    {Role::kSelectFixation, "select_fixation"},
    {Role::kSelectTools, "select_tools"},
    {Role::kInternal, "internal"},
    {Role::kExternal, "external"},
    {Role::kSelectGrip, "select_grip"},
});
static_assert(CoversEnum(kRoleNames));

constexpr auto kVerdictNames = std::to_array<EnumName<Verdict>>({
    {Verdict::kNone, ""},
    {Verdict::kYes, "YES"},
    {Verdict::kNo, "NO"},
});
static_assert(CoversEnum(kVerdictNames));

constexpr auto kOutcomeNames = std::to_array<EnumName<Outcome>>({
    {Outcome::kOk, "ok"},
    {Outcome::kTransport, "transport"},
    {Outcome::kHttpError, "http_error"},
    {Outcome::kTruncated, "truncated"},
    {Outcome::kRefusal, "refusal"},
    {Outcome::kContentFilter, "content_filter"},
    {Outcome::kEmpty, "empty"},
    {Outcome::kParseError, "parse_error"},
    {Outcome::kSchemaError, "schema_error"},
    {Outcome::kInvalidIds, "invalid_ids"},
});
static_assert(CoversEnum(kOutcomeNames));

constexpr auto kRecordModeNames = std::to_array<EnumName<RecordMode>>({
    {RecordMode::kNone, "none"},
    {RecordMode::kOnce, "once"},
    {RecordMode::kNewEpisodes, "new_episodes"},
    {RecordMode::kAll, "all"},
});
static_assert(CoversEnum(kRecordModeNames));

}  // namespace

const char* RoleName(Role role) { return NameOf(kRoleNames, role); }
std::optional<Role> ParseRole(std::string_view s) { return ParseName(kRoleNames, s); }

ContentPart ContentPart::Text(std::string t) {
  ContentPart p;
  p.text = std::move(t);
  return p;
}

ContentPart ContentPart::Picture(std::shared_ptr<const Image> img) {
  ContentPart p;
  p.image = std::move(img);
  return p;
}

const char* VerdictName(Verdict v) { return NameOf(kVerdictNames, v, ""); }

const char* OutcomeName(Outcome o) { return NameOf(kOutcomeNames, o); }

const char* ProviderName(Provider p) { return NameOf(kProviderNames, p); }
std::optional<Provider> ParseProvider(std::string_view s) { return ParseName(kProviderNames, s); }

const char* ApiName(Api a) { return NameOf(kApiNames, a); }
std::optional<Api> ParseApi(std::string_view s) { return ParseName(kApiNames, s); }

const char* RecordModeName(RecordMode m) { return NameOf(kRecordModeNames, m); }
std::optional<RecordMode> ParseRecordMode(std::string_view s) {
  return ParseName(kRecordModeNames, s);
}

}  // namespace replanbench::vlm

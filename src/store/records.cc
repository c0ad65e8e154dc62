#include "replanbench/store/records.h"

#include <chrono>
#include <cstdio>
#include <ctime>

#include "replanbench/common/enum_names.h"

namespace replanbench::store {

namespace {

constexpr auto kCorrectionNames = std::to_array<EnumName<CorrectionMode>>({
    {CorrectionMode::kNone, "none"},
    {CorrectionMode::kInternal, "internal"},
    {CorrectionMode::kExternal, "external"},
    {CorrectionMode::kFull, "full"},
});
static_assert(CoversEnum(kCorrectionNames));

constexpr auto kOutcomeNames = std::to_array<EnumName<Outcome>>({
    {Outcome::kSuccess, "Success"},
    {Outcome::kSelectionFailure, "SelectionFailure"},
    {Outcome::kExecutionFailure, "ExecutionFailure"},
    {Outcome::kInfraError, "InfraError"},
    {Outcome::kNotReached, "NotReached"},
    {Outcome::kUnexecutable, "Unexecutable"},
});
static_assert(CoversEnum(kOutcomeNames));

constexpr auto kInternalNames = std::to_array<EnumName<InternalVerdict>>({
    {InternalVerdict::kNotRun, "not_run"},
    {InternalVerdict::kAccept, "accept"},
    {InternalVerdict::kRejectFormat, "reject_format"},
    {InternalVerdict::kRejectConsistency, "reject"},
    {InternalVerdict::kError, "error"},
});
static_assert(CoversEnum(kInternalNames));

constexpr auto kExternalNames = std::to_array<EnumName<ExternalVerdict>>({
    {ExternalVerdict::kNotRun, "not_run"},
    {ExternalVerdict::kYes, "yes"},
    {ExternalVerdict::kNo, "no"},
    {ExternalVerdict::kError, "error"},
});
static_assert(CoversEnum(kExternalNames));

}  // namespace

const char* CorrectionModeName(CorrectionMode mode) { return NameOf(kCorrectionNames, mode); }
std::optional<CorrectionMode> ParseCorrectionMode(std::string_view name) {
  return ParseName(kCorrectionNames, name);
}
CorrectionMode ParseCorrectionModeOrThrow(std::string_view name, std::string_view where) {
  return ParseNameOrThrow(kCorrectionNames, name, where);
}

const char* OutcomeName(Outcome outcome) { return NameOf(kOutcomeNames, outcome); }
std::optional<Outcome> ParseOutcome(std::string_view name) {
  return ParseName(kOutcomeNames, name);
}

const char* InternalVerdictName(InternalVerdict v) { return NameOf(kInternalNames, v); }
std::optional<InternalVerdict> ParseInternalVerdict(std::string_view name) {
  return ParseName(kInternalNames, name);
}

const char* ExternalVerdictName(ExternalVerdict v) { return NameOf(kExternalNames, v); }
std::optional<ExternalVerdict> ParseExternalVerdict(std::string_view name) {
  return ParseName(kExternalNames, name);
}

std::string NowUtcIso() {
  const auto now = std::chrono::system_clock::now();
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count();
  const std::time_t secs = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[96];
  std::snprintf(buf, sizeof(buf), "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(ms % 1000));
  return buf;
}

std::string ConfigRecord::Key() const {
  return vlm_config + "|" + CorrectionModeName(corrections) + "|" + scenario_set + "|" +
         std::to_string(seed) + "|" + variant;
}

std::string EpisodeRecord::Key() const {
  return config.Key() + "/" + scenario_id + "#" + std::to_string(trial);
}

}  // namespace replanbench::store

#include "replanbench/store/records.h"

#include <chrono>
#include <cstdio>
#include <ctime>

namespace replanbench::store {

namespace {

template <class E, std::size_t N>
bool ParseName(std::string_view name, const char* const (&names)[N], E* out) {
  for (std::size_t i = 0; i < N; ++i) {
    if (name == names[i]) {
      *out = static_cast<E>(i);
      return true;
    }
  }
  return false;
}

constexpr const char* kCorrectionNames[] = {"none", "internal", "external", "full"};
constexpr const char* kOutcomeNames[] = {"Success",    "SelectionFailure", "ExecutionFailure",
                                         "InfraError", "NotReached",       "Unexecutable"};
constexpr const char* kInternalNames[] = {"not_run", "accept", "reject_format", "reject", "error"};
constexpr const char* kExternalNames[] = {"not_run", "yes", "no", "error"};

}  // namespace

const char* CorrectionModeName(CorrectionMode mode) {
  return kCorrectionNames[static_cast<int>(mode)];
}
bool ParseCorrectionMode(std::string_view name, CorrectionMode* out) {
  return ParseName(name, kCorrectionNames, out);
}

const char* OutcomeName(Outcome outcome) { return kOutcomeNames[static_cast<int>(outcome)]; }
bool ParseOutcome(std::string_view name, Outcome* out) {
  return ParseName(name, kOutcomeNames, out);
}

const char* InternalVerdictName(InternalVerdict v) { return kInternalNames[static_cast<int>(v)]; }
bool ParseInternalVerdict(std::string_view name, InternalVerdict* out) {
  return ParseName(name, kInternalNames, out);
}

const char* ExternalVerdictName(ExternalVerdict v) { return kExternalNames[static_cast<int>(v)]; }
bool ParseExternalVerdict(std::string_view name, ExternalVerdict* out) {
  return ParseName(name, kExternalNames, out);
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

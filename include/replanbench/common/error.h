// Errors by kind (house style, practice 3).
//
// - Broken invariants: RB_CHECK in check.h.
// - Bad user input (CLI, scenario, model file, config): InputError, whose message names the
//   file, the path inside it, what was found and what was expected.
// - Expected run-time outcomes (IK without solution, planner timeout, HTTP failure, unparsable
//   answer): Result<T>, an expected value or an Error whose code says whether a retry makes
//   sense.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

#include <tl/expected.hpp>

namespace replanbench {

// Thrown for bad user input. The message is complete and user-facing.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}

  // Formats "FILE: at PATH: expected EXPECTED, found FOUND".
  static InputError At(std::string_view file, std::string_view path, std::string_view expected,
                       std::string_view found);
};

// Raised when MuJoCo reports an error through its user hook (see sim/world.h).
class SimError : public std::runtime_error {
 public:
  explicit SimError(const std::string& message) : std::runtime_error(message) {}
};

// Run-time outcome classes. Retryable() says whether repeating the same call may help.
enum class ErrorCode {
  kNoSolution,     // IK found no solution, no grasp left, ...
  kTimeout,        // planner or HTTP timed out
  kTransport,      // connection refused, DNS, TLS
  kHttpStatus,     // non-2xx after retries
  kRateLimited,    // 429 after retries
  kParse,          // an answer could not be parsed
  kInvalid,        // an answer parsed but broke a domain rule
  kNotFound,       // a record (cassette entry, file) is absent
  kIo,             // file system
  kInternal,       // anything else
};

const char* ErrorCodeName(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;

  bool Retryable() const {
    return code == ErrorCode::kTimeout || code == ErrorCode::kTransport ||
           code == ErrorCode::kRateLimited;
  }
  std::string ToString() const;
};

template <class T>
using Result = tl::expected<T, Error>;

inline tl::unexpected<Error> MakeError(ErrorCode code, std::string message) {
  return tl::unexpected<Error>(Error{code, std::move(message)});
}

}  // namespace replanbench

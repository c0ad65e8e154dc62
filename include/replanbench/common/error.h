// Errors by kind (the rule and where each is caught: docs/ARCHITECTURE.md#errors). A bug is
// RB_CHECK (check.h). An exception ends the unit of work it happens in: InputError (bad user
// input; the message names the file, the path inside it, what was found and what was
// expected; exit 2), SimError (the simulator failed: the episode ends as InfraError; exit 3
// outside an episode), StoreError (the results database or an output file could not be written
// or read: the episode ends as InfraError; exit 4 outside an episode). An expected run-time
// outcome its caller decides on is a [[nodiscard]] Result<T> whose Error code says whether a
// retry makes sense; a caller that cannot go on converts it into the exception of its kind.
// Exceptions are caught by the episode runner and by main (exit_code.h); the other catches are
// the boundaries docs/ARCHITECTURE.md#errors lists. A parser returns optional or Result.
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

// Thrown when the simulator fails: MuJoCo reports an error through its user hook (see
// sim/mujoco_guard.h), a planner search hits its wall-clock safety net, the GL context fails.
class SimError : public std::runtime_error {
 public:
  explicit SimError(const std::string& message) : std::runtime_error(message) {}
};

// Thrown when the results database (store/store.h) cannot be written or read: SQLite or the
// file system failed, or a write was refused where the writer cannot go on.
class StoreError : public std::runtime_error {
 public:
  explicit StoreError(const std::string& message) : std::runtime_error(message) {}
};

// Run-time outcome classes. Retryable() says whether repeating the same call may help.
enum class ErrorCode {
  kNoSolution,   // IK found no solution, no grasp left, ...
  kTimeout,      // planner or HTTP timed out
  kTransport,    // connection refused, DNS, TLS
  kHttpStatus,   // non-2xx after retries
  kRateLimited,  // 429 after retries
  kParse,        // an answer could not be parsed
  kInvalid,      // an answer parsed but broke a domain rule
  kNotFound,     // a record (cassette entry, file) is absent
  kIo,           // file system
  kInternal,     // anything else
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

// A value or an Error. [[nodiscard]]: dropping one drops the error it may hold (write
// `(void)r;` where that is the intent).
template <class T>
class [[nodiscard]] Result : public tl::expected<T, Error> {
 public:
  using tl::expected<T, Error>::expected;
  Result(tl::expected<T, Error> e) : tl::expected<T, Error>(std::move(e)) {}  // NOLINT
};

inline tl::unexpected<Error> MakeError(ErrorCode code, std::string message) {
  return tl::unexpected<Error>(Error{code, std::move(message)});
}

}  // namespace replanbench

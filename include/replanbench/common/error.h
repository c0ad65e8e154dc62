// Errors by kind (house style, practice 3; the rule is docs/ARCHITECTURE.md#errors).
//
// - Broken invariants (a bug): RB_CHECK in check.h aborts with file and line.
// - Exceptions, for a failure that ends the unit of work it happens in, which no caller in
//   between can act on:
//     InputError  bad user input (CLI, scenario, model file, config, run directory): ends the
//                 run; the message names the file, the path inside it, what was found and what
//                 was expected. The CLI exits 2.
//     SimError    the simulator failed (MuJoCo's error hook, the planner's wall-clock safety
//                 net, the GL context): ends the episode as InfraError; the CLI exits 3 when
//                 it happens outside an episode.
//     StoreError  the results database could not be written or read: ends the episode as
//                 InfraError; the CLI exits 4 when it happens outside an episode.
// - Expected run-time outcomes a caller decides on (IK without solution, planner timeout, HTTP
//   failure, unparsable answer, a store write refused): Result<T>, an expected value or an
//   Error whose code says whether a retry makes sense. A caller that cannot go on converts it
//   into the exception of its kind (the episode runner turns a failed store write into a
//   StoreError).
// Exceptions are caught in exactly two places: the episode runner (SimError and StoreError end
// that episode, the others keep running) and main (exit code).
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

template <class T>
using Result = tl::expected<T, Error>;

inline tl::unexpected<Error> MakeError(ErrorCode code, std::string message) {
  return tl::unexpected<Error>(Error{code, std::move(message)});
}

}  // namespace replanbench

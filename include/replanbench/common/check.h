// Invariant checks: a broken invariant is a bug, so it aborts with file and line.
//
// Thread-safe; no units. RB_CHECK is for bugs only: bad user input is an InputError and an
// expected run-time outcome a Result (error.h).
#pragma once

#include <cstdio>
#include <cstdlib>

namespace replanbench::internal {

[[noreturn]] inline void CheckFailed(const char* expr, const char* file, int line,
                                     const char* msg) {
  std::fprintf(stderr, "%s:%d: check failed: %s%s%s\n", file, line, expr, msg[0] ? ": " : "", msg);
  std::abort();
}

}  // namespace replanbench::internal

// RB_CHECK(cond) aborts with the expression, file and line when cond is false.
#define RB_CHECK(cond)                                                                \
  do {                                                                                \
    if (!(cond)) ::replanbench::internal::CheckFailed(#cond, __FILE__, __LINE__, ""); \
  } while (0)

// RB_CHECK_MSG(cond, msg) adds a C-string message.
#define RB_CHECK_MSG(cond, msg)                                                          \
  do {                                                                                   \
    if (!(cond)) ::replanbench::internal::CheckFailed(#cond, __FILE__, __LINE__, (msg)); \
  } while (0)

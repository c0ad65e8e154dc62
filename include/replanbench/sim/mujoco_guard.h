// MuJoCo 2.2.2's process-wide error and warning hooks, made safe for C++ and threads.
//
// With no hook, a MuJoCo error prints, waits on stdin and calls exit(1). InstallMujocoHooks()
// installs, once per process, an error hook that longjmps back to the innermost active
// GuardedCall on the calling thread (never throwing a C++ exception through MuJoCo's C frames)
// and a warning hook that records the text in a per-thread buffer. Every call into MuJoCo that
// can raise an error goes through GuardedCall; World and Sim do this for their own calls.
//
// Threads: the landing pad, the message and the warning buffer are per thread, so episodes on
// different threads are isolated. Errors: GuardedCall returns MuJoCo's message ("" on success);
// GuardedCallOrThrow throws SimError; a MuJoCo error outside any guard aborts (a bug). After an
// error the mjData involved must be reset or discarded.
#pragma once

#include <string>
#include <vector>

namespace replanbench::sim {

// Installs the hooks (idempotent, thread-safe). World::Load calls it.
void InstallMujocoHooks();

namespace internal {
// Runs fn(arg) with an error landing pad. Returns true when MuJoCo raised no error; otherwise
// false with MuJoCo's message in *error. fn must only call MuJoCo: its frame is abandoned by
// longjmp, so it may not own objects with destructors.
bool RunGuarded(void (*fn)(void*), void* arg, std::string* error);
}  // namespace internal

// Calls f() (a lambda that only calls MuJoCo C functions and owns nothing with a destructor)
// under the error guard. Returns MuJoCo's error message, or an empty string on success.
template <class F>
std::string GuardedCall(F&& f) {
  std::string error;
  F* p = &f;
  internal::RunGuarded([](void* a) { (*static_cast<F*>(a))(); }, p, &error);
  return error;
}

// Like GuardedCall, but throws SimError("WHAT: MuJoCo error: MESSAGE") on error.
template <class F>
void GuardedCallOrThrow(const char* what, F&& f);

// Moves out the MuJoCo warnings recorded on this thread by the warning hook.
std::vector<std::string> TakeThreadWarnings();

[[noreturn]] void ThrowSimError(const char* what, const std::string& message);

template <class F>
void GuardedCallOrThrow(const char* what, F&& f) {
  std::string error = GuardedCall(std::forward<F>(f));
  if (!error.empty()) ThrowSimError(what, error);
}

}  // namespace replanbench::sim

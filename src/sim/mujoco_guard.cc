#include "replanbench/sim/mujoco_guard.h"

#include <malloc.h>
#include <mujoco/mujoco.h>

#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include "replanbench/common/error.h"
#include "replanbench/common/provenance.h"

namespace replanbench::sim {

namespace {

// per-thread landing pad of the innermost RunGuarded, and what the hooks recorded
thread_local std::jmp_buf* tls_landing = nullptr;
thread_local char tls_error[1024];
thread_local std::vector<std::string>* tls_warnings = nullptr;

std::vector<std::string>& ThreadWarnings() {
  if (!tls_warnings) tls_warnings = new std::vector<std::string>();  // freed at thread exit
  return *tls_warnings;
}

struct WarningsReaper {
  ~WarningsReaper() {
    delete tls_warnings;
    tls_warnings = nullptr;
  }
};
thread_local WarningsReaper tls_reaper;

extern "C" void ErrorHook(const char* msg) {
  std::snprintf(tls_error, sizeof(tls_error), "%s", msg ? msg : "(no message)");
  if (tls_landing) std::longjmp(*tls_landing, 1);
  // an unguarded MuJoCo call is a bug in this program: stop loudly rather than let MuJoCo
  // continue on a broken state
  std::fprintf(stderr, "MuJoCo error outside a guarded call: %s\n", tls_error);
  std::abort();
}

extern "C" void WarningHook(const char* msg) {
  (void)tls_reaper;
  ThreadWarnings().emplace_back(msg ? msg : "(no message)");
}

}  // namespace

void InstallMujocoHooks() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ErrorHook;
    mju_user_warning = WarningHook;
    RegisterLibraryVersion("MuJoCo", mj_versionString());
    // Every mjData of the cell is about 5 MB (nstack) that mj_makeData zeroes; glibc serves
    // blocks that large by mmap and unmaps them on free (or trims them off a thread's heap), so
    // each Sim, judge, planner world and IK scratch faulted 1,300 fresh pages in again: 10-15 ms
    // per mjData on the 2-core host, a fifth of an episode's CPU. Blocks up to 32 MB now come
    // from the heap and stay there for the next mjData (bench/RESULTS.md, "mjData reuse").
    // Process-wide; memory is bounded by the peak of live mjData, as before.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
  });
}

namespace internal {

bool RunGuarded(void (*fn)(void*), void* arg, std::string* error) {
  InstallMujocoHooks();
  std::jmp_buf landing;
  std::jmp_buf* previous = tls_landing;
  tls_landing = &landing;
  if (setjmp(landing) == 0) {
    fn(arg);
    tls_landing = previous;
    return true;
  }
  tls_landing = previous;
  if (error) *error = tls_error;
  return false;
}

}  // namespace internal

std::vector<std::string> TakeThreadWarnings() {
  std::vector<std::string> out;
  out.swap(ThreadWarnings());
  return out;
}

void ThrowSimError(const char* what, const std::string& message) {
  throw SimError(std::string(what) + ": MuJoCo error: " + message);
}

}  // namespace replanbench::sim

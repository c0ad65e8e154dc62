// How a command ends, and the process exit code of each way (README "Exit codes"). `main` is
// the one place that turns an exception into an exit code, through ExitStatusOf; subcommands
// return an Exit for the ways they end themselves (infrastructure errors in a run, an
// interrupt, a failed verdict).
#pragma once

#include <exception>
#include <string>

namespace replanbench {

enum class Exit {
  kDone,            // 0
  kFailed,          // 1: a verdict was negative (certify), or a bug reached main
  kInput,           // 2: bad user input (InputError, a user's path the file system refuses)
  kInfrastructure,  // 3: the simulator or a model service failed (SimError, InfraError episodes)
  kStore,           // 4: the results database or an output file failed (StoreError)
  kInterrupted,     // 130: SIGINT or SIGTERM; every finished step is kept
};

int ExitCodeOf(Exit exit);

struct ExitStatus {
  Exit exit = Exit::kFailed;
  std::string message;  // one line for stderr ("error: ...")
};

// The kind of the exception `e` (not null) and its message for the user.
ExitStatus ExitStatusOf(const std::exception_ptr& e);

}  // namespace replanbench

#include "replanbench/common/exit_code.h"

#include <filesystem>

#include "replanbench/common/error.h"

namespace replanbench {

int ExitCodeOf(Exit exit) {
  switch (exit) {
    case Exit::kDone:
      return 0;
    case Exit::kFailed:
      return 1;
    case Exit::kInput:
      return 2;
    case Exit::kInfrastructure:
      return 3;
    case Exit::kStore:
      return 4;
    case Exit::kInterrupted:
      return 130;
  }
  return 1;
}

// the one place that turns an exception into an exit: main's
ExitStatus ExitStatusOf(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const InputError& x) {
    return {Exit::kInput, std::string("error: ") + x.what()};
  } catch (const std::filesystem::filesystem_error& x) {
    // a path the user gave that the file system cannot resolve (a symlink loop, no permission)
    return {Exit::kInput, std::string("error: ") + x.what()};
  } catch (const SimError& x) {
    return {Exit::kInfrastructure, std::string("simulation error: ") + x.what()};
  } catch (const StoreError& x) {
    // the message names the database or the output file and what failed
    return {Exit::kStore, std::string("error: ") + x.what()};
  } catch (const std::exception& x) {
    return {Exit::kFailed, std::string("internal error: ") + x.what()};
  } catch (...) {
    return {Exit::kFailed, "internal error: an exception that is not a std::exception"};
  }
}

}  // namespace replanbench

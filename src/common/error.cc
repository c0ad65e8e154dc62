#include "replanbench/common/error.h"

namespace replanbench {

InputError InputError::At(std::string_view file, std::string_view path,
                          std::string_view expected, std::string_view found) {
  std::string msg(file);
  msg += ": at ";
  msg += path.empty() ? std::string_view("(root)") : path;
  msg += ": expected ";
  msg += expected;
  msg += ", found ";
  msg += found;
  return InputError(msg);
}

const char* ErrorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kNoSolution: return "no_solution";
    case ErrorCode::kTimeout: return "timeout";
    case ErrorCode::kTransport: return "transport";
    case ErrorCode::kHttpStatus: return "http_status";
    case ErrorCode::kRateLimited: return "rate_limited";
    case ErrorCode::kParse: return "parse";
    case ErrorCode::kInvalid: return "invalid";
    case ErrorCode::kNotFound: return "not_found";
    case ErrorCode::kIo: return "io";
    case ErrorCode::kInternal: return "internal";
  }
  return "unknown";
}

std::string Error::ToString() const { return std::string(ErrorCodeName(code)) + ": " + message; }

}  // namespace replanbench

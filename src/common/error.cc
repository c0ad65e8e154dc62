#include "replanbench/common/error.h"

#include "replanbench/common/enum_names.h"

namespace replanbench {

InputError InputError::At(std::string_view file, std::string_view path, std::string_view expected,
                          std::string_view found) {
  std::string msg(file);
  msg += ": at ";
  msg += path.empty() ? std::string_view("(root)") : path;
  msg += ": expected ";
  msg += expected;
  msg += ", found ";
  msg += found;
  return InputError(msg);
}

constexpr auto kErrorCodeNames =
    std::to_array<EnumName<ErrorCode>>({{ErrorCode::kNoSolution, "no_solution"},
                                        {ErrorCode::kTimeout, "timeout"},
                                        {ErrorCode::kTransport, "transport"},
                                        {ErrorCode::kHttpStatus, "http_status"},
                                        {ErrorCode::kRateLimited, "rate_limited"},
                                        {ErrorCode::kParse, "parse"},
                                        {ErrorCode::kInvalid, "invalid"},
                                        {ErrorCode::kNotFound, "not_found"},
                                        {ErrorCode::kIo, "io"},
                                        {ErrorCode::kInternal, "internal"}});
static_assert(CoversEnum(kErrorCodeNames));

const char* ErrorCodeName(ErrorCode code) { return NameOf(kErrorCodeNames, code, "unknown"); }

std::string Error::ToString() const { return std::string(ErrorCodeName(code)) + ": " + message; }

}  // namespace replanbench

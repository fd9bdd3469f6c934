// The error value used across splash for expected failures (I/O, bad input, bad configuration,
// non-convergence). Bugs use SPLASH_CHECK (core/check.h) instead.
//
// Result<T> is tl::expected<T, Error>; Status is Result<void>. Error::message names the file,
// line, field or frame that caused the failure. ExitCodeFor() maps an error to the exit code
// convention of the splash command (docs/formats/errors.md): 2 for usage/configuration errors
// (flags, TOML files, impossible values), 1 for everything else (a bad data file, I/O, runtime).
// All types are value types and thread-compatible.
#pragma once

#include <string>
#include <utility>

#include <fmt/format.h>
#include <tl/expected.hpp>

namespace splash::core {

enum class ErrorCode {
  kInvalidArgument,  // bad configuration value, impossible parameter, usage error (exit 2)
  kConfig,           // configuration file cannot be parsed, unknown key, wrong type (exit 2)
  kIo,               // file cannot be opened, read or written (exit 1)
  kData,             // input data is malformed or insufficient (exit 1)
  kRuntime,          // algorithm failure, non-convergence (exit 1)
};

struct Error {
  ErrorCode code = ErrorCode::kRuntime;
  std::string message;

  // Returns a copy with `context` prepended ("context: message").
  Error WithContext(const std::string& context) const {
    return Error{code, context + ": " + message};
  }
};

template <typename T>
using Result = tl::expected<T, Error>;
using Status = tl::expected<void, Error>;

inline tl::unexpected<Error> MakeError(ErrorCode code, std::string message) {
  return tl::unexpected<Error>(Error{code, std::move(message)});
}

template <typename... Args>
tl::unexpected<Error> Fail(ErrorCode code, fmt::format_string<Args...> f, Args&&... args) {
  return MakeError(code, fmt::format(f, std::forward<Args>(args)...));
}

inline Status Ok() { return {}; }

// Exit code of the splash command for an error: 2 usage/config, 1 otherwise.
inline int ExitCodeFor(const Error& e) {
  return (e.code == ErrorCode::kInvalidArgument || e.code == ErrorCode::kConfig) ? 2 : 1;
}

}  // namespace splash::core

// Propagates an error from an expression returning Status or Result<T>.
#define SPLASH_RETURN_IF_ERROR(expr)                                    \
  do {                                                                  \
    auto splash_status_ = (expr);                                       \
    if (!splash_status_) return tl::unexpected(splash_status_.error()); \
  } while (0)

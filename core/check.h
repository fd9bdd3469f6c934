// SPLASH_CHECK(cond, fmt, args...): aborts with file, line, the failed condition and a formatted
// message when an invariant is broken. For bugs only; expected failures return core::Error.
// Always on (Release too): the cost is one branch, and a broken invariant must never write data.
#pragma once

#include <cstdio>
#include <cstdlib>

#include <fmt/format.h>

namespace splash::core::internal {
[[noreturn]] inline void CheckFailed(const char* file, int line, const char* cond,
                                     const std::string& msg) {
  std::fprintf(stderr, "%s:%d: CHECK failed: %s %s\n", file, line, cond, msg.c_str());
  std::fflush(stderr);
  std::abort();
}
}  // namespace splash::core::internal

#define SPLASH_CHECK(cond, ...)                                             \
  do {                                                                      \
    if (!(cond)) [[unlikely]] {                                             \
      ::splash::core::internal::CheckFailed(__FILE__, __LINE__, #cond,      \
                                            ::fmt::format("" __VA_ARGS__)); \
    }                                                                       \
  } while (0)

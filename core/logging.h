// Logging setup: spdlog to stderr (data goes to files or stdout, never mixed with logs).
// Call InitLogging once from main() before any other thread starts. Libraries log with
// spdlog::info/warn/... and never configure sinks themselves.
#pragma once

namespace splash::core {

enum class Verbosity { kQuiet, kNormal, kVerbose };

// kQuiet: warnings and errors only; kNormal: info; kVerbose: debug.
void InitLogging(Verbosity verbosity);

}  // namespace splash::core

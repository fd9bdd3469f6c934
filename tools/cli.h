// RunCli: the whole `splash` command line as a function, so that it runs in-process: main()
// calls it with argv, the Python module (python/) with the words of the equivalent command and
// its keyword arguments and in-memory inputs in `global` (tools/command.h). Same parsing, same
// validation, same outputs and exit codes (0 ok, 1 runtime or data failure, 2 usage or
// configuration) as the executable. Not thread-safe (one call at a time per process: the report
// stream and the logger are process-wide).
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "tools/command.h"

namespace splash::tools {

struct CliCall {
  std::vector<std::string> args;  // args[0] is the program name ("splash")
  GlobalFlags global;             // keyword_config, frames, detections (command_line is set here)
  std::FILE* out = stdout;        // the commands' report
  bool init_logging = true;       // false: keep the caller's spdlog logger (the Python module's)
};

// Parses and runs one subcommand. --help and --version print to `out`. A std::bad_alloc or other
// exception escapes (main() turns it into exit 1).
int RunCli(CliCall call);

// The TOML keys a subcommand reads from --config and keyword arguments, in its binding order
// ("dem": those of `dem run`); empty for an unknown subcommand or one without a config.
std::vector<std::string> ConfigKeys(const std::string& subcommand);

}  // namespace splash::tools

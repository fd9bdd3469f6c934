// The shape of a splash subcommand: Register() adds flags to a CLI11 subcommand, Run() is called
// after parsing and returns the process exit code (0 ok, 1 runtime failure, 2 usage/config).
// Each subcommand lives in tools/cmd_<name>.cc and is listed in tools/main.cc.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <string>

#include "core/error.h"

namespace splash::tools {

struct GlobalFlags {
  bool quiet = false;
  bool verbose = false;
  std::string command_line;  // the full command line, for provenance
};

class Command {
 public:
  virtual ~Command() = default;
  virtual void Register(CLI::App* sub) = 0;
  virtual int Run(const GlobalFlags& global) = 0;
};

// Logs `e` (as an error line on stderr) and returns its exit code.
int ReportError(const core::Error& e);

std::unique_ptr<Command> MakeInfoCommand();
std::unique_ptr<Command> MakeGammaCommand();
std::unique_ptr<Command> MakeGammaCoverageCommand();
std::unique_ptr<Command> MakeSynthSamplesCommand();
std::unique_ptr<Command> MakeSynthCommand();
std::unique_ptr<Command> MakeTrackCommand();
std::unique_ptr<Command> MakeDemCommand();
std::unique_ptr<Command> MakeCompareCommand();

}  // namespace splash::tools

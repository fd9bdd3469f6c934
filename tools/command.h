// The shape of a splash subcommand: Register() adds flags to a CLI11 subcommand, Run() is called
// after parsing and returns the process exit code (0 ok, 1 runtime failure, 2 usage/config).
// Each subcommand lives in tools/cmd_<name>.cc and is listed in tools/main.cc.
#pragma once

#include <CLI/CLI.hpp>

#include <opencv2/core.hpp>

#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/table.h"

namespace splash::tools {

struct GlobalFlags {
  bool quiet = false;
  bool verbose = false;
  std::string command_line;  // the full command line, for provenance
  // In-process calls (tools/cli.h: the Python module) only; a command line leaves them empty.
  // TOML text applied after --config, overriding it: the call's keyword arguments. Its unknown
  // keys and wrong types are errors as in a file, named "keyword arguments".
  std::string keyword_config;
  // `splash track`: frames in memory (views of the caller's arrays, not copied; the positional
  // FRAMES argument then only names them in messages), or detections to be linked (the columns
  // of `--detections`).
  const std::vector<cv::Mat>* frames = nullptr;
  const core::Table* detections = nullptr;
};

class Command {
 public:
  virtual ~Command() = default;
  virtual void Register(CLI::App* sub) = 0;
  virtual int Run(const GlobalFlags& global) = 0;
  // The keys of its configuration (OptionBinder::Keys), after Register(); none by default.
  virtual std::vector<std::string> ConfigKeys() const { return {}; }
};

// Logs `e` (as an error line on stderr) and returns its exit code.
int ReportError(const core::Error& e);

// Where the commands print their report (results, tables): stdout, or the stream an in-process
// caller gave RunCli (tools/cli.h).
std::FILE* Out();

// Applies the --config file `config_file` (none when empty) to `binder`, then the in-process
// caller's keyword arguments (global.keyword_config), which take precedence.
class OptionBinder;
core::Status ApplyConfigs(OptionBinder* binder, const std::string& config_file,
                          const GlobalFlags& global);

std::unique_ptr<Command> MakeInfoCommand();
std::unique_ptr<Command> MakeGammaCommand();
std::unique_ptr<Command> MakeGammaCoverageCommand();
std::unique_ptr<Command> MakeSynthSamplesCommand();
std::unique_ptr<Command> MakeSynthCommand();
std::unique_ptr<Command> MakeTrackCommand();
std::unique_ptr<Command> MakeDemCommand();
std::unique_ptr<Command> MakeCompareCommand();

}  // namespace splash::tools

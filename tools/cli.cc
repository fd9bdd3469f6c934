// RunCli (tools/cli.h): the subcommand table, parsing and dispatch of the splash command.
#include "tools/cli.h"

#include <omp.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <map>
#include <memory>

#include "core/logging.h"
#include "core/version.h"
#include "tools/option_binder.h"

namespace splash::tools {

namespace {
std::FILE* g_out = stdout;

struct Entry {
  const char* name;
  const char* help;
  std::unique_ptr<Command> command;
};

// The subcommands, in the order --help lists them.
std::vector<Entry> Entries() {
  std::vector<Entry> entries;
  entries.push_back({"synth", "synthetic wind-tunnel PTV image sequence with exact ground truth",
                     MakeSynthCommand()});
  entries.push_back({"track",
                     "image sequence -> detections, tracks and calibrated grain velocities",
                     MakeTrackCommand()});
  entries.push_back({"gamma",
                     "gamma(13d +- 5d) and profiles with cluster-bootstrap 95 % intervals from "
                     "samples tables",
                     MakeGammaCommand()});
  entries.push_back({"gamma-coverage",
                     "coverage study of the gamma intervals on synthetic data with known gamma",
                     MakeGammaCoverageCommand()});
  entries.push_back({"synth-samples",
                     "synthetic samples table with exactly known gamma (correlated PTV-like data)",
                     MakeSynthSamplesCommand()});
  entries.push_back({"dem",
                     "2D DEM of steady sediment transport coupled to the 1D mixing-length fluid",
                     MakeDemCommand()});
  entries.push_back({"compare",
                     "gamma against Theta/Theta_t for experiment runs and DEM cases: figures, "
                     "tables, report",
                     MakeCompareCommand()});
  entries.push_back(
      {"info", "print version, git revision and library versions", MakeInfoCommand()});

  return entries;
}

}  // namespace

int ReportError(const core::Error& e) {
  spdlog::error("{}", e.message);
  return core::ExitCodeFor(e);
}

std::FILE* Out() { return g_out; }

core::Status ApplyConfigs(OptionBinder* binder, const std::string& config_file,
                          const GlobalFlags& global) {
  SPLASH_RETURN_IF_ERROR(binder->ApplyConfig(config_file));
  if (global.keyword_config.empty()) return core::Ok();
  return binder->ApplyConfigText(global.keyword_config, "keyword arguments");
}

std::vector<std::string> ConfigKeys(const std::string& subcommand) {
  CLI::App app;
  for (Entry& e : Entries()) {
    if (subcommand != e.name) continue;
    e.command->Register(app.add_subcommand(e.name, e.help));
    return e.command->ConfigKeys();
  }
  return {};
}

int RunCli(CliCall call) {
  std::vector<char*> argv_ptrs;
  for (std::string& a : call.args) argv_ptrs.push_back(a.data());
  const int argc = static_cast<int>(argv_ptrs.size());
  char** argv = argv_ptrs.data();
  // The report stream and the OpenMP thread count (--threads sets it) for this call, restored
  // however it ends: an in-process caller's next call starts from its own settings.
  struct Scope {
    std::FILE* saved;
    int threads;
    explicit Scope(std::FILE* f) : saved(g_out), threads(omp_get_max_threads()) { g_out = f; }
    ~Scope() {
      g_out = saved;
      omp_set_num_threads(threads);
    }
  } scope(call.out);
  CLI::App app{
      "splash: grain tracking (PTV) and DEM of wind-blown sand, with gamma(13d +- 5d) and its "
      "95 % intervals"};
  app.require_subcommand(1);
  app.set_version_flag("--version",
                       fmt::format("splash {} (git {})", core::Version(), core::GitRevision()));
  GlobalFlags global = std::move(call.global);
  global.command_line.clear();
  app.add_flag("-q,--quiet", global.quiet, "only warnings and errors on stderr");
  app.add_flag("-v,--verbose", global.verbose, "debug output on stderr");
  for (int i = 0; i < argc; ++i) global.command_line += (i ? " " : "") + std::string(argv[i]);

  std::vector<Entry> entries = Entries();

  std::map<CLI::App*, Command*> by_app;
  for (Entry& e : entries) {
    CLI::App* sub = app.add_subcommand(e.name, e.help);
    e.command->Register(sub);
    by_app[sub] = e.command.get();
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // A first word that is no subcommand (a typo) is named, with the list.
    if (argc > 1 && argv[1][0] != '-' && by_app.size() > 0) {
      bool known = false;
      for (const Entry& en : entries) known = known || std::string(en.name) == argv[1];
      if (!known) {
        std::string names;
        for (const Entry& en : entries) names += std::string(names.empty() ? "" : ", ") + en.name;
        std::fprintf(stderr, "splash: unknown subcommand '%s' (Subcommands: %s; splash --help)\n",
                     argv[1], names.c_str());
        return 2;
      }
    }
    app.exit(e);
    if (argc == 1) std::fprintf(stderr, "Subcommands: splash --help lists them\n");
    return 2;
  }
  if (call.init_logging) {
    core::InitLogging(global.quiet     ? core::Verbosity::kQuiet
                      : global.verbose ? core::Verbosity::kVerbose
                                       : core::Verbosity::kNormal);
  }
  for (auto& [sub, command] : by_app) {
    if (sub->parsed()) return command->Run(global);
  }
  return 2;
}

}  // namespace splash::tools

// OptionBinder: binds one Options field to a TOML key and (optionally) a command-line flag, so
// that a subcommand reads `--config FILE.toml` first and flags given on the command line win.
//
// Usage in a subcommand:  binder.Add("bootstrap.resamples", "--resamples", &opts.resamples, "...");
// after CLI11 parsing:    ApplyConfig() (unknown keys -> kConfig error with line), then
//                         ResolvedToml() for provenance. Not thread-safe; lives in tools/ only.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "core/error.h"
#include "core/option_fields.h"

namespace splash::tools {

class OptionBinder {
 public:
  using Target = core::OptionTarget;

  explicit OptionBinder(CLI::App* app) : app_(app) {}

  // Binds `key` in the TOML file and, when `flag` is non-empty, a CLI flag to `*target`.
  // The target's current value is the default shown by --help.
  template <typename T>
  CLI::Option* Add(const std::string& key, const std::string& flag, T* target,
                   const std::string& help) {
    CLI::Option* opt = nullptr;
    if (!flag.empty()) {
      if constexpr (std::is_same_v<T, bool>) {
        opt = app_->add_flag(flag, *target, help + " (config: " + key + ")");
      } else {
        opt =
            app_->add_option(flag, *target, help + " (config: " + key + ")")->capture_default_str();
        // CLI11 would wrap "-1" to 2^64 - 1 for an unsigned target (a seed): refuse a sign.
        if constexpr (std::is_unsigned_v<T>) {
          opt->check(CLI::Validator(
              [](std::string& v) -> std::string {
                return v.find('-') == std::string::npos ? std::string()
                                                        : "must be a non-negative integer";
              },
              "UINT"));
        }
      }
    }
    bindings_.push_back({key, Target(target), opt});
    fields_.Add(key, Target(target));
    return opt;
  }

  // Loads `config_path` (empty: no file) into every bound target whose flag was not given, and
  // fails on unknown keys or wrong types (kConfig, file:line).
  core::Status ApplyConfig(const std::string& config_path);
  // The same for TOML text (`source_name` names it in errors); no flag counts as given.
  core::Status ApplyConfigText(const std::string& text, const std::string& source_name);

  // Every bound key with its final value, as a TOML document (sections from dotted keys; the
  // format of core::OptionFields::ToToml).
  std::string ResolvedToml() const { return fields_.ToToml(); }

  // Every bound key, in binding order.
  std::vector<std::string> Keys() const {
    std::vector<std::string> keys;
    for (const Binding& b : bindings_) keys.push_back(b.key);
    return keys;
  }

 private:
  struct Binding {
    std::string key;
    Target target;
    CLI::Option* option;
  };
  CLI::App* app_;
  std::vector<Binding> bindings_;
  core::OptionFields fields_;  // the same keys and targets, for the TOML text in and out
};

}  // namespace splash::tools

// Reading TOML files for the modules that walk the table themselves (campaigns, sweeps); the
// keyed, claim-checked reader is ConfigFile (core/config_file.h), which uses these too.
// Failures are kConfig: "FILE: configuration file not found" or "FILE:LINE:COLUMN: reason".
#pragma once

#include <filesystem>
#include <string>

#include <toml++/toml.h>

#include "core/error.h"

namespace splash::core {

Result<toml::table> ParseToml(const std::string& text, const std::string& source_name);
Result<toml::table> ReadTomlFile(const std::filesystem::path& path);

}  // namespace splash::core

#include "core/toml_file.h"

#include "core/atomic_file.h"

namespace splash::core {

Result<toml::table> ParseToml(const std::string& text, const std::string& source_name) {
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& err) {
    return Fail(ErrorCode::kConfig, "{}:{}:{}: {}", source_name, err.source().begin.line,
                err.source().begin.column, err.description());
  }
}

Result<toml::table> ReadTomlFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return Fail(ErrorCode::kConfig, "{}: configuration file not found", path.string());
  }
  auto text = ReadWholeFile(path);
  if (!text) return Fail(ErrorCode::kConfig, "{}", text.error().message);
  return ParseToml(*text, path.string());
}

}  // namespace splash::core

#include "core/option_fields.h"

#include <map>

#include <fmt/format.h>

#include "core/config_file.h"

namespace splash::core {

std::string TomlLiteral(const OptionTarget& target) {
  return std::visit(
      [](auto* p) -> std::string {
        using T = std::decay_t<decltype(*p)>;
        if constexpr (std::is_same_v<T, std::string>) {
          std::string esc;
          for (char c : *p) {
            if (c == '"' || c == '\\') esc.push_back('\\');
            esc.push_back(c);
          }
          return "\"" + esc + "\"";
        } else if constexpr (std::is_same_v<T, bool>) {
          return *p ? "true" : "false";
        } else if constexpr (std::is_same_v<T, double>) {
          std::string s = fmt::format("{}", *p);
          if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
          return s;
        } else {
          return fmt::format("{}", *p);
        }
      },
      target);
}

std::string ToTomlDocument(const std::vector<std::pair<std::string, std::string>>& fields) {
  std::map<std::string, std::vector<std::string>> sections;  // "" = top level
  for (const auto& [key, value] : fields) {
    const size_t dot = key.rfind('.');
    const std::string section = dot == std::string::npos ? "" : key.substr(0, dot);
    const std::string leaf = dot == std::string::npos ? key : key.substr(dot + 1);
    sections[section].push_back(leaf + " = " + value);
  }
  std::string out;
  for (const auto& [section, lines] : sections) {
    if (!section.empty()) out += "\n[" + section + "]\n";
    for (const std::string& l : lines) out += l + "\n";
  }
  return out;
}

std::string OptionFields::ToToml() const {
  std::vector<std::pair<std::string, std::string>> kv;
  for (const Field& f : fields_) kv.emplace_back(f.key, TomlLiteral(f.target));
  return ToTomlDocument(kv);
}

Status OptionFields::FromToml(const std::string& text, const std::string& source_name,
                              bool require_all) const {
  auto cf = ConfigFile::Parse(text, source_name);
  if (!cf) return tl::unexpected(cf.error());
  for (const Field& f : fields_) {
    if (require_all && !cf->Has(f.key)) {
      return Fail(ErrorCode::kConfig, "{}: key '{}' is missing", source_name, f.key);
    }
    SPLASH_RETURN_IF_ERROR(std::visit([&](auto* p) { return cf->Get(f.key, p); }, f.target));
  }
  return cf->CheckNoUnknownKeys();
}

}  // namespace splash::core

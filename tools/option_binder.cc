#include "tools/option_binder.h"

#include <map>

#include <fmt/format.h>

#include "core/config_file.h"

namespace splash::tools {

core::Status OptionBinder::ApplyConfig(const std::string& config_path) {
  if (config_path.empty()) return core::Ok();
  auto cf = core::ConfigFile::Load(config_path);
  if (!cf) return tl::unexpected(cf.error());
  for (Binding& b : bindings_) {
    const bool from_cli = b.option != nullptr && b.option->count() > 0;
    if (from_cli) {
      // Still claim the key so that it is not reported as unknown, but keep the flag's value.
      std::visit(
          [&](auto* p) {
            auto copy = *p;
            (void)cf->Get(b.key, &copy);
          },
          b.target);
      continue;
    }
    core::Status st = std::visit([&](auto* p) { return cf->Get(b.key, p); }, b.target);
    if (!st) return st;
  }
  return cf->CheckNoUnknownKeys();
}

core::Status OptionBinder::ApplyConfigText(const std::string& text,
                                           const std::string& source_name) {
  auto cf = core::ConfigFile::Parse(text, source_name);
  if (!cf) return tl::unexpected(cf.error());
  for (Binding& b : bindings_) {
    core::Status st = std::visit([&](auto* p) { return cf->Get(b.key, p); }, b.target);
    if (!st) return st;
  }
  return cf->CheckNoUnknownKeys();
}

std::string OptionBinder::ResolvedToml() const {
  std::map<std::string, std::vector<std::string>> sections;  // "" = top level
  for (const Binding& b : bindings_) {
    size_t dot = b.key.rfind('.');
    std::string section = dot == std::string::npos ? "" : b.key.substr(0, dot);
    std::string leaf = dot == std::string::npos ? b.key : b.key.substr(dot + 1);
    std::string value = std::visit(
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
        b.target);
    sections[section].push_back(leaf + " = " + value);
  }
  std::string out;
  for (const auto& [section, lines] : sections) {
    if (!section.empty()) out += "\n[" + section + "]\n";
    for (const std::string& l : lines) out += l + "\n";
  }
  return out;
}

}  // namespace splash::tools

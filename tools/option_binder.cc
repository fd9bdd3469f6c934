#include "tools/option_binder.h"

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
  return fields_.FromToml(text, source_name, /*require_all=*/false);
}

}  // namespace splash::tools

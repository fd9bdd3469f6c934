#include "core/config_file.h"

#include <set>

#include "core/toml_file.h"

namespace splash::core {

struct ConfigFile::Impl {
  toml::table table;
  std::set<std::string> claimed;
};

ConfigFile::ConfigFile() : impl_(std::make_unique<Impl>()) {}
ConfigFile::~ConfigFile() = default;
ConfigFile::ConfigFile(ConfigFile&&) noexcept = default;
ConfigFile& ConfigFile::operator=(ConfigFile&&) noexcept = default;

Result<ConfigFile> ConfigFile::Parse(const std::string& text, const std::string& source_name) {
  auto table = ParseToml(text, source_name);
  if (!table) return tl::unexpected(table.error());
  ConfigFile cf;
  cf.impl_->table = std::move(*table);
  cf.source_ = source_name;
  return cf;
}

Result<ConfigFile> ConfigFile::Load(const std::filesystem::path& path) {
  auto table = ReadTomlFile(path);
  if (!table) return tl::unexpected(table.error());
  ConfigFile cf;
  cf.impl_->table = std::move(*table);
  cf.source_ = path.string();
  return cf;
}

bool ConfigFile::Has(const std::string& key) const {
  return static_cast<bool>(impl_->table.at_path(key));
}

namespace {
template <typename T>
Status GetImpl(toml::table& table, std::set<std::string>& claimed, const std::string& source,
               const std::string& key, T* out, const char* type_name) {
  toml::node_view<toml::node> node = table.at_path(key);
  claimed.insert(key);
  if (!node) return Ok();
  std::optional<T> v;
  if constexpr (std::is_same_v<T, double>) {
    if (auto d = node.value<double>()) v = *d;  // accepts integers too
  } else if constexpr (std::is_same_v<T, int64_t>) {
    if (node.is_integer()) v = node.value<int64_t>();
  } else if constexpr (std::is_same_v<T, bool>) {
    if (node.is_boolean()) v = node.value<bool>();
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (node.is_string()) v = node.value<std::string>();
  }
  if (!v) {
    return Fail(ErrorCode::kConfig, "{}:{}: key '{}' must be {}", source,
                node.node()->source().begin.line, key, type_name);
  }
  *out = *v;
  return Ok();
}
}  // namespace

Status ConfigFile::Get(const std::string& key, double* out) {
  return GetImpl(impl_->table, impl_->claimed, source_, key, out, "a number");
}
Status ConfigFile::Get(const std::string& key, int64_t* out) {
  return GetImpl(impl_->table, impl_->claimed, source_, key, out, "an integer");
}
Status ConfigFile::Get(const std::string& key, int* out) {
  int64_t v = *out;
  SPLASH_RETURN_IF_ERROR(Get(key, &v));
  if (v < INT32_MIN || v > INT32_MAX) {
    return Fail(ErrorCode::kConfig, "{}:{}: key '{}' is out of range", source_,
                impl_->table.at_path(key).node()->source().begin.line, key);
  }
  *out = static_cast<int>(v);
  return Ok();
}
Status ConfigFile::Get(const std::string& key, uint64_t* out) {
  int64_t v = static_cast<int64_t>(*out);
  SPLASH_RETURN_IF_ERROR(Get(key, &v));
  if (v < 0) {
    return Fail(ErrorCode::kConfig, "{}:{}: key '{}' must be non-negative", source_,
                impl_->table.at_path(key).node()->source().begin.line, key);
  }
  *out = static_cast<uint64_t>(v);
  return Ok();
}
Status ConfigFile::Get(const std::string& key, bool* out) {
  return GetImpl(impl_->table, impl_->claimed, source_, key, out, "true or false");
}
Status ConfigFile::Get(const std::string& key, std::string* out) {
  return GetImpl(impl_->table, impl_->claimed, source_, key, out, "a string");
}
Status ConfigFile::Get(const std::string& key, std::vector<double>* out) {
  toml::node_view<toml::node> node = impl_->table.at_path(key);
  impl_->claimed.insert(key);
  if (!node) return Ok();
  const toml::array* arr = node.as_array();
  std::vector<double> v;
  bool ok = arr != nullptr;
  if (ok) {
    for (const toml::node& e : *arr) {
      auto d = e.value<double>();
      if (!d) {
        ok = false;
        break;
      }
      v.push_back(*d);
    }
  }
  if (!ok) {
    return Fail(ErrorCode::kConfig, "{}:{}: key '{}' must be an array of numbers", source_,
                node.node()->source().begin.line, key);
  }
  *out = std::move(v);
  return Ok();
}

Status ConfigFile::CheckNoUnknownKeys() const {
  Status result = Ok();
  std::function<void(const toml::table&, const std::string&)> walk =
      [&](const toml::table& t, const std::string& prefix) {
        for (const auto& [k, node] : t) {
          if (!result) return;
          std::string key =
              prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
          if (impl_->claimed.count(key)) continue;
          if (const toml::table* sub = node.as_table()) {
            bool any_below = false;
            for (const std::string& c : impl_->claimed) {
              if (c.rfind(key + ".", 0) == 0) any_below = true;
            }
            if (any_below) {
              walk(*sub, key);
              continue;
            }
          }
          result = Fail(ErrorCode::kConfig, "{}:{}: unknown key '{}'", source_,
                        node.source().begin.line, key);
        }
      };
  walk(impl_->table, "");
  return result;
}

}  // namespace splash::core

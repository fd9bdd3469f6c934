#include "sim/sweep.h"

#include <fmt/format.h>

#include <toml++/toml.h>

#include <algorithm>
#include <set>
#include "core/toml_file.h"

namespace splash::sim {
namespace {

using core::ErrorCode;

// A TOML literal for a scalar node, or "" when the node is not a number, string or boolean.
std::string Literal(const toml::node& n) {
  if (auto v = n.as_integer()) return std::to_string(v->get());
  if (auto v = n.as_floating_point()) return fmt::format("{}", v->get());
  if (auto v = n.as_boolean()) return v->get() ? "true" : "false";
  if (auto v = n.as_string()) {
    std::string q = "\"";
    for (char c : v->get()) {
      if (c == '"' || c == '\\') q += '\\';
      q += c;
    }
    return q + "\"";
  }
  return "";
}

// The folder-name part of a value: strings unquoted, characters outside [A-Za-z0-9.-_] as '-'.
std::string NamePart(const std::string& key, const std::string& literal) {
  const size_t dot = key.rfind('.');
  const std::string s =
      fmt::format("{}{}", dot == std::string::npos ? key : key.substr(dot + 1), literal);
  std::string out;
  for (char c : s) {
    if (c == '"') continue;
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_';
    out += ok ? c : '-';
  }
  return out;
}

// The entries of a table in file order (toml++ iterates in key order).
std::vector<std::pair<std::string, const toml::node*>> InFileOrder(const toml::table& t) {
  std::vector<std::pair<std::string, const toml::node*>> v;
  for (auto&& [k, n] : t) v.emplace_back(std::string(k.str()), &n);
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    const auto& sa = a.second->source().begin;
    const auto& sb = b.second->source().begin;
    return sa.line != sb.line ? sa.line < sb.line : sa.column < sb.column;
  });
  return v;
}

std::string Where(const std::filesystem::path& p, const toml::node& n) {
  return fmt::format("{}:{}", p.string(), n.source().begin.line);
}

}  // namespace

core::Result<SweepSpec> LoadSweep(const std::filesystem::path& path) {
  auto parsed = core::ReadTomlFile(path);
  if (!parsed) return tl::unexpected(parsed.error());
  toml::table& t = *parsed;
  SweepSpec spec;
  spec.source = path;
  for (auto&& [k, v] : t) {
    const std::string key(k.str());
    if (key == "base") {
      if (!v.is_string())
        return core::Fail(ErrorCode::kConfig, "{}: base must be a string", Where(path, v));
      spec.base = path.parent_path() / std::string(*v.value<std::string>());
    } else if (key == "output_dir") {
      if (!v.is_string()) {
        return core::Fail(ErrorCode::kConfig, "{}: output_dir must be a string", Where(path, v));
      }
      spec.output_dir = std::string(*v.value<std::string>());
    } else if (key == "jobs") {
      if (!v.is_integer() || *v.value<int64_t>() < 0) {
        return core::Fail(ErrorCode::kConfig, "{}: jobs must be an integer >= 0", Where(path, v));
      }
      spec.jobs = static_cast<int>(*v.value<int64_t>());
    } else if (key != "set" && key != "grid" && key != "case") {
      return core::Fail(ErrorCode::kConfig,
                        "{}: unknown key '{}' (expected base, output_dir, jobs, [set], [grid], "
                        "[[case]])",
                        Where(path, v), key);
    }
  }
  auto scalar_table = [&](const toml::table& tab, const char* what,
                          std::vector<std::pair<std::string, std::string>>* out) -> core::Status {
    for (const auto& [k, v] : InFileOrder(tab)) {
      const std::string lit = Literal(*v);
      if (lit.empty()) {
        return core::Fail(ErrorCode::kConfig, "{}: {} key '{}' must be a number, string or boolean",
                          Where(path, *v), what, k);
      }
      out->emplace_back(k, lit);
    }
    return core::Ok();
  };
  std::vector<std::pair<std::string, std::string>> set;
  if (auto* s = t["set"].as_table()) SPLASH_RETURN_IF_ERROR(scalar_table(*s, "[set]", &set));
  std::string set_text;
  for (const auto& [k, v] : set) set_text += fmt::format("{} = {}\n", k, v);

  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
  if (auto* g = t["grid"].as_table()) {
    for (const auto& [k, node] : InFileOrder(*g)) {
      const toml::node& v = *node;
      auto* arr = v.as_array();
      if (!arr || arr->empty()) {
        return core::Fail(ErrorCode::kConfig, "{}: [grid] key '{}' must be a non-empty array",
                          Where(path, v), k);
      }
      std::vector<std::string> vals;
      for (auto&& e : *arr) {
        const std::string lit = Literal(e);
        if (lit.empty()) {
          return core::Fail(ErrorCode::kConfig,
                            "{}: [grid] key '{}': values must be numbers, strings or booleans",
                            Where(path, v), k);
        }
        vals.push_back(lit);
      }
      grid.emplace_back(k, std::move(vals));
    }
  }
  std::vector<std::vector<std::pair<std::string, std::string>>> combos;
  if (!grid.empty()) {
    combos.push_back({});
    for (const auto& [k, vals] : grid) {
      std::vector<std::vector<std::pair<std::string, std::string>>> next;
      for (const auto& c : combos) {
        for (const auto& v : vals) {
          auto e = c;
          e.emplace_back(k, v);
          next.push_back(std::move(e));
        }
      }
      combos = std::move(next);
    }
  }
  if (auto* cs = t["case"].as_array()) {
    for (auto&& c : *cs) {
      auto* tab = c.as_table();
      if (!tab)
        return core::Fail(ErrorCode::kConfig, "{}: [[case]] must be tables", Where(path, c));
      std::vector<std::pair<std::string, std::string>> keys;
      SPLASH_RETURN_IF_ERROR(scalar_table(*tab, "[[case]]", &keys));
      combos.push_back(std::move(keys));
    }
  }
  if (combos.empty()) {
    return core::Fail(ErrorCode::kConfig, "{}: no case (give a [grid] or [[case]] entries)",
                      path.string());
  }
  std::set<std::string> names;
  for (size_t i = 0; i < combos.size(); ++i) {
    SweepCase sc;
    sc.index = static_cast<int>(i);
    sc.keys = combos[i];
    sc.overlay = set_text;
    std::string given;
    sc.keys.clear();
    for (const auto& [k, v] : combos[i]) {
      if (k == "name") {  // a [[case]]'s own folder name, not a run option
        given = NamePart("", v);
        continue;
      }
      sc.keys.emplace_back(k, v);
      sc.overlay += fmt::format("{} = {}\n", k, v);
      sc.name += fmt::format("{}{}", sc.name.empty() ? "" : "_", NamePart(k, v));
    }
    if (!given.empty()) sc.name = given;
    if (sc.name.empty()) sc.name = fmt::format("case{}", i);
    if (!names.insert(sc.name).second) {
      return core::Fail(ErrorCode::kConfig, "{}: two cases share the folder name '{}'",
                        path.string(), sc.name);
    }
    spec.cases.push_back(std::move(sc));
  }
  return spec;
}

}  // namespace splash::sim

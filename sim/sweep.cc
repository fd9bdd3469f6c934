#include "sim/sweep.h"

#include <fmt/format.h>

#include <toml++/toml.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <set>
#include <thread>

#include "core/toml_file.h"
#include "sim/run_case.h"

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

using KeyValues = std::vector<std::pair<std::string, std::string>>;

// base, output_dir and jobs; any other top-level key but [set], [grid] and [[case]] is an error.
core::Status ReadTopLevel(const std::filesystem::path& path, const toml::table& t,
                          SweepSpec* spec) {
  for (auto&& [k, v] : t) {
    const std::string key(k.str());
    if (key == "base") {
      if (!v.is_string())
        return core::Fail(ErrorCode::kConfig, "{}: base must be a string", Where(path, v));
      spec->base = path.parent_path() / std::string(*v.value<std::string>());
    } else if (key == "output_dir") {
      if (!v.is_string()) {
        return core::Fail(ErrorCode::kConfig, "{}: output_dir must be a string", Where(path, v));
      }
      spec->output_dir = std::string(*v.value<std::string>());
    } else if (key == "jobs") {
      if (!v.is_integer() || *v.value<int64_t>() < 0) {
        return core::Fail(ErrorCode::kConfig, "{}: jobs must be an integer >= 0", Where(path, v));
      }
      spec->jobs = static_cast<int>(*v.value<int64_t>());
    } else if (key != "set" && key != "grid" && key != "case") {
      return core::Fail(ErrorCode::kConfig,
                        "{}: unknown key '{}' (expected base, output_dir, jobs, [set], [grid], "
                        "[[case]])",
                        Where(path, v), key);
    }
  }
  return core::Ok();
}

// The (key, literal) entries of a table of scalars in file order (`what` names it in errors).
core::Status ScalarTable(const std::filesystem::path& path, const toml::table& tab,
                         const char* what, KeyValues* out) {
  for (const auto& [k, v] : InFileOrder(tab)) {
    const std::string lit = Literal(*v);
    if (lit.empty()) {
      return core::Fail(ErrorCode::kConfig, "{}: {} key '{}' must be a number, string or boolean",
                        Where(path, *v), what, k);
    }
    out->emplace_back(k, lit);
  }
  return core::Ok();
}

// [grid]: each key with its non-empty array of literals, in file order.
core::Result<std::vector<std::pair<std::string, std::vector<std::string>>>> ReadGrid(
    const std::filesystem::path& path, const toml::table& g) {
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
  for (const auto& [k, node] : InFileOrder(g)) {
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
  return grid;
}

// Every combination of the grid's values, the last key varying fastest (none for no grid).
std::vector<KeyValues> GridCombinations(
    const std::vector<std::pair<std::string, std::vector<std::string>>>& grid) {
  std::vector<KeyValues> combos;
  if (grid.empty()) return combos;
  combos.push_back({});
  for (const auto& [k, vals] : grid) {
    std::vector<KeyValues> next;
    for (const auto& c : combos) {
      for (const auto& v : vals) {
        auto e = c;
        e.emplace_back(k, v);
        next.push_back(std::move(e));
      }
    }
    combos = std::move(next);
  }
  return combos;
}

// The cases of `combos`, each with its overlay (the [set] text, then its own keys) and folder
// name (from its keys, or its `name`); two cases with one folder name are an error.
core::Status NameCases(const std::filesystem::path& path, const std::string& set_text,
                       const std::vector<KeyValues>& combos, SweepSpec* spec) {
  std::set<std::string> names;
  for (size_t i = 0; i < combos.size(); ++i) {
    SweepCase sc;
    sc.index = static_cast<int>(i);
    sc.overlay = set_text;
    std::string given;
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
    spec->cases.push_back(std::move(sc));
  }
  return core::Ok();
}

}  // namespace

core::Result<SweepSpec> LoadSweep(const std::filesystem::path& path) {
  auto parsed = core::ReadTomlFile(path);
  if (!parsed) return tl::unexpected(parsed.error());
  toml::table& t = *parsed;
  SweepSpec spec;
  spec.source = path;
  SPLASH_RETURN_IF_ERROR(ReadTopLevel(path, t, &spec));
  KeyValues set;
  if (auto* s = t["set"].as_table()) SPLASH_RETURN_IF_ERROR(ScalarTable(path, *s, "[set]", &set));
  std::string set_text;
  for (const auto& [k, v] : set) set_text += fmt::format("{} = {}\n", k, v);
  std::vector<KeyValues> combos;
  if (auto* g = t["grid"].as_table()) {
    auto grid = ReadGrid(path, *g);
    if (!grid) return tl::unexpected(grid.error());
    combos = GridCombinations(*grid);
  }
  if (auto* cs = t["case"].as_array()) {
    for (auto&& c : *cs) {
      auto* tab = c.as_table();
      if (!tab)
        return core::Fail(ErrorCode::kConfig, "{}: [[case]] must be tables", Where(path, c));
      KeyValues keys;
      SPLASH_RETURN_IF_ERROR(ScalarTable(path, *tab, "[[case]]", &keys));
      combos.push_back(std::move(keys));
    }
  }
  if (combos.empty()) {
    return core::Fail(ErrorCode::kConfig, "{}: no case (give a [grid] or [[case]] entries)",
                      path.string());
  }
  SPLASH_RETURN_IF_ERROR(NameCases(path, set_text, combos, &spec));
  return spec;
}

core::Result<int> RunSweep(const SweepSpec& spec, const std::vector<SweepCaseConfig>& configs,
                           const SweepRunOptions& options) {
  const int n = static_cast<int>(spec.cases.size());
  if (configs.size() != spec.cases.size() || options.task_index >= n) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "RunSweep: {} configurations and task index {} for {} cases", configs.size(),
                      options.task_index, n);
  }
  const std::filesystem::path& out = options.output_dir;
  std::vector<int> todo;
  for (int i = 0; i < n; ++i) {
    if (options.task_index >= 0 && i != options.task_index) continue;
    if (std::filesystem::exists(SummaryPath(out / spec.cases[i].name))) {
      spdlog::info("sweep: {} finished already, skipped", spec.cases[i].name);
      continue;
    }
    todo.push_back(i);
  }
  if (!options.run_cases || todo.empty()) return 0;
  int jobs = options.jobs > 0 ? options.jobs
             : spec.jobs > 0  ? spec.jobs
                              : static_cast<int>(std::thread::hardware_concurrency());
  jobs = std::max(1, std::min(jobs, static_cast<int>(todo.size())));
  spdlog::info("sweep: {} case(s) to run in {}, {} at once", todo.size(), out.string(), jobs);
  std::atomic<size_t> next{0};
  std::atomic<int> nfail{0};
  std::mutex log_mu;
  auto worker = [&] {
    for (size_t k; (k = next.fetch_add(1)) < todo.size();) {
      const SweepCase& c = spec.cases[todo[k]];
      CaseOptions co;
      co.dir = out / c.name;
      co.config_toml = configs[todo[k]].toml;
      co.command_line = options.command_line;
      co.max_steps = options.max_steps;
      co.paraview = options.paraview;
      co.log_name = c.name;
      auto r = std::filesystem::exists(CheckpointPath(co.dir))
                   ? ResumeCase(co)
                   : RunCase(configs[todo[k]].options, co);
      if (!r) {
        std::lock_guard<std::mutex> lock(log_mu);
        spdlog::error("sweep: case {} failed: {}", c.name, r.error().message);
        ++nfail;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  return nfail.load();
}

}  // namespace splash::sim

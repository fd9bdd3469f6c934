#include "compare/campaign.h"

#include <fmt/format.h>

#include <toml++/toml.h>

#include <algorithm>
#include <map>
#include "core/toml_file.h"

namespace splash::compare {
namespace {

namespace fs = std::filesystem;
using core::ErrorCode;

// The campaign file being read: its folder (relative paths start there) and FILE:LINE of a node.
struct Source {
  fs::path path, base;
  std::string Where(const toml::node& n) const {
    return fmt::format("{}:{}", path.string(), n.source().begin.line);
  }
};

core::Status CheckTopLevelKeys(const toml::table& t, const Source& src) {
  for (auto&& [k, v] : t) {
    const std::string key(k.str());
    if (key != "title" && key != "thresholds" && key != "run" && key != "dem") {
      return core::Fail(ErrorCode::kConfig,
                        "{}: unknown key '{}' (expected title, [thresholds], [[run]], [dem])",
                        src.Where(v), key);
    }
  }
  return {};
}

// [thresholds]: u*_t per sand label, m/s, each > 0.
core::Result<std::map<std::string, double>> ReadThresholds(const toml::table& t,
                                                           const Source& src) {
  std::map<std::string, double> thresholds;
  if (auto* th = t["thresholds"].as_table()) {
    for (auto&& [k, v] : *th) {
      auto x = v.value<double>();
      if (!x || !(*x > 0)) {
        return core::Fail(ErrorCode::kConfig, "{}: thresholds.{} must be a number > 0 (u*_t, m/s)",
                          src.Where(v), k.str());
      }
      thresholds[std::string(k.str())] = *x;
    }
  }
  return thresholds;
}

core::Status CheckRunKeys(const toml::table& r, const Source& src) {
  static const char* known[] = {"label",       "name",   "samples", "frames",
                                "calibration", "u_star", "u_star_t"};
  for (auto&& [k, v] : r) {
    const std::string key(k.str());
    if (std::find_if(std::begin(known), std::end(known), [&](const char* s) { return key == s; }) ==
        std::end(known)) {
      return core::Fail(ErrorCode::kConfig, "{}: [[run]] has an unknown key '{}'", src.Where(v),
                        key);
    }
  }
  return {};
}

// A run's inputs: exactly one of samples or frames, frames with a calibration, each existing
// (a frames pattern with * or ? is checked when it is read).
core::Status ReadRunInputs(const toml::table& r, const Source& src, const std::string& at,
                           CampaignRun* run) {
  auto path_of = [&](const char* key) -> fs::path {
    auto* n = r.get(key);
    if (!n || !n->is_string()) return {};
    return src.base / std::string(*n->value<std::string>());
  };
  run->samples = path_of("samples");
  run->frames = path_of("frames");
  run->calibration = path_of("calibration");
  if (run->samples.empty() == run->frames.empty()) {
    return core::Fail(ErrorCode::kConfig,
                      "{}: run '{}' needs exactly one of samples (a tracked file) or frames", at,
                      run->name);
  }
  if (!run->frames.empty() && run->calibration.empty()) {
    return core::Fail(ErrorCode::kConfig, "{}: run '{}' has frames but no calibration", at,
                      run->name);
  }
  for (const fs::path& p : {run->samples, run->calibration}) {
    if (!p.empty() && !fs::exists(p)) {
      return core::Fail(ErrorCode::kData, "{}: run '{}': {} does not exist", at, run->name,
                        p.string());
    }
  }
  if (!run->frames.empty() && !fs::exists(run->frames) &&
      run->frames.string().find_first_of("*?") == std::string::npos) {
    return core::Fail(ErrorCode::kData, "{}: run '{}': frames {} do not exist", at, run->name,
                      run->frames.string());
  }
  return {};
}

// u_star (optional) and u_star_t (the run's own, else its label's [thresholds] entry), m/s.
core::Status ReadRunSpeeds(const toml::table& r, const Source& src, const std::string& at,
                           const std::map<std::string, double>& thresholds, CampaignRun* run) {
  if (auto* n = r.get("u_star")) {
    auto x = n->value<double>();
    if (!x || !(*x > 0)) {
      return core::Fail(ErrorCode::kConfig, "{}: run '{}': u_star must be > 0 (m/s)", src.Where(*n),
                        run->name);
    }
    run->u_star = *x;
  }
  if (auto* n = r.get("u_star_t")) {
    auto x = n->value<double>();
    if (!x || !(*x > 0)) {
      return core::Fail(ErrorCode::kConfig, "{}: run '{}': u_star_t must be > 0 (m/s)",
                        src.Where(*n), run->name);
    }
    run->u_star_t = *x;
  } else if (thresholds.count(run->label)) {
    run->u_star_t = thresholds.at(run->label);
  } else {
    return core::Fail(ErrorCode::kConfig,
                      "{}: run '{}' has no threshold u*_t: give u_star_t or [thresholds] {} = ...",
                      at, run->name, run->label);
  }
  return {};
}

// One [[run]] entry; `index` names a run without a name (label_index).
core::Result<CampaignRun> ReadRun(const toml::node& node, int index, const Source& src,
                                  const std::map<std::string, double>& thresholds) {
  auto* r = node.as_table();
  if (!r)
    return core::Fail(ErrorCode::kConfig, "{}: [[run]] entries must be tables", src.Where(node));
  CampaignRun run;
  run.line = static_cast<int>(node.source().begin.line);
  const std::string at = fmt::format("{}:{}", src.path.string(), run.line);
  SPLASH_RETURN_IF_ERROR(CheckRunKeys(*r, src));
  run.label = r->get("label") ? r->get("label")->value_or(std::string()) : "";
  if (run.label.empty()) {
    return core::Fail(ErrorCode::kConfig, "{}: [[run]] needs a label (the sand: fine, coarse, ...)",
                      at);
  }
  run.name = r->get("name") ? r->get("name")->value_or(std::string())
                            : fmt::format("{}_{}", run.label, index);
  SPLASH_RETURN_IF_ERROR(ReadRunInputs(*r, src, at, &run));
  SPLASH_RETURN_IF_ERROR(ReadRunSpeeds(*r, src, at, thresholds, &run));
  return run;
}

// [dem] sweep: every finished case (a folder with summary.json) of the sweep folder, sorted.
core::Status ReadDemSweep(const std::string& folder, const Source& src, Campaign* c) {
  c->dem_sweep = src.base / folder;
  if (!fs::is_directory(c->dem_sweep)) {
    return core::Fail(ErrorCode::kData, "{}: [dem] sweep folder {} does not exist",
                      src.path.string(), c->dem_sweep.string());
  }
  std::vector<fs::path> found;
  for (const auto& e : fs::directory_iterator(c->dem_sweep)) {
    if (e.is_directory() && fs::exists(e.path() / "summary.json")) found.push_back(e.path());
  }
  if (found.empty()) {
    return core::Fail(ErrorCode::kData,
                      "{}: [dem] sweep folder {} holds no finished case (no */summary.json)",
                      src.path.string(), c->dem_sweep.string());
  }
  std::sort(found.begin(), found.end());
  c->dem_cases.insert(c->dem_cases.end(), found.begin(), found.end());
  return {};
}

// [dem]: a sweep folder and/or a list of case folders.
core::Status ReadDem(const toml::table& dem, const Source& src, Campaign* c) {
  for (auto&& [k, v] : dem) {
    if (k.str() != "sweep" && k.str() != "cases") {
      return core::Fail(ErrorCode::kConfig, "{}: [dem] has an unknown key '{}' (sweep, cases)",
                        src.Where(v), k.str());
    }
  }
  if (auto s = dem["sweep"].value<std::string>()) SPLASH_RETURN_IF_ERROR(ReadDemSweep(*s, src, c));
  if (auto* cases = dem["cases"].as_array()) {
    for (auto&& n : *cases) {
      auto s = n.value<std::string>();
      if (!s)
        return core::Fail(ErrorCode::kConfig, "{}: [dem] cases must be strings", src.Where(n));
      const fs::path p = src.base / *s;
      if (!fs::is_directory(p)) {
        return core::Fail(ErrorCode::kData, "{}: [dem] case folder {} does not exist", src.Where(n),
                          p.string());
      }
      c->dem_cases.push_back(p);
    }
  }
  return {};
}

}  // namespace

core::Result<Campaign> LoadCampaign(const fs::path& path) {
  auto parsed = core::ReadTomlFile(path);
  if (!parsed) return tl::unexpected(parsed.error());
  toml::table& t = *parsed;
  const Source src{path, path.parent_path()};
  Campaign c;
  c.source = path;
  SPLASH_RETURN_IF_ERROR(CheckTopLevelKeys(t, src));
  if (auto s = t["title"].value<std::string>()) c.title = *s;
  auto thresholds = ReadThresholds(t, src);
  if (!thresholds) return tl::unexpected(thresholds.error());
  if (auto* runs = t["run"].as_array()) {
    int index = 0;
    for (auto&& node : *runs) {
      auto run = ReadRun(node, index, src, *thresholds);
      if (!run) return tl::unexpected(run.error());
      for (const CampaignRun& other : c.runs) {
        if (other.name == run->name) {
          return core::Fail(ErrorCode::kConfig, "{}: two runs are named '{}'",
                            fmt::format("{}:{}", path.string(), run->line), run->name);
        }
      }
      c.runs.push_back(std::move(*run));
      ++index;
    }
  }
  if (auto* dem = t["dem"].as_table()) SPLASH_RETURN_IF_ERROR(ReadDem(*dem, src, &c));
  if (c.runs.empty() && c.dem_cases.empty()) {
    return core::Fail(ErrorCode::kConfig, "{}: no [[run]] and no [dem] case: nothing to compare",
                      path.string());
  }
  return c;
}

}  // namespace splash::compare

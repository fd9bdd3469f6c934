#include "core/provenance.h"

#include <unistd.h>

#include <chrono>
#include <ctime>

#include <nlohmann/json.hpp>

#include "core/version.h"

namespace splash::core {

Provenance Provenance::Current(const std::string& command_line, const std::string& config_toml) {
  Provenance p;
  p.version = Version();
  p.git_revision = GitRevision();
  p.command_line = command_line;
  p.config_toml = config_toml;
  std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  p.created_utc = buf;
  char host[256] = {0};
  if (gethostname(host, sizeof host - 1) == 0) p.host = host;
  return p;
}

std::string Provenance::SeedsString() const {
  std::string s;
  for (const auto& [k, v] : seeds) s += fmt::format("{}{}={}", s.empty() ? "" : ";", k, v);
  return s;
}

std::string Provenance::ToJson() const {
  nlohmann::json j;
  j["tool"] = tool;
  j["version"] = version;
  j["git_revision"] = git_revision;
  j["command_line"] = command_line;
  j["config_toml"] = config_toml;
  j["seeds"] = seeds;
  j["created_utc"] = created_utc;
  j["host"] = host;
  return j.dump(2);
}

std::vector<std::string> Provenance::ToCsvComments() const {
  std::vector<std::string> c = {fmt::format("tool: {} {}", tool, version),
                                fmt::format("git_revision: {}", git_revision),
                                fmt::format("command_line: {}", command_line),
                                fmt::format("seeds: {}", SeedsString()),
                                fmt::format("created_utc: {}", created_utc),
                                fmt::format("host: {}", host),
                                "config:"};
  for (const std::string& line : [&] {
         std::vector<std::string> lines;
         std::string cur;
         for (char ch : config_toml) {
           if (ch == '\n') {
             lines.push_back(cur);
             cur.clear();
           } else {
             cur.push_back(ch);
           }
         }
         if (!cur.empty()) lines.push_back(cur);
         return lines;
       }()) {
    c.push_back("  " + line);
  }
  return c;
}

Status WriteProvenance(H5Group& parent, const Provenance& p) {
  auto g = parent.RequireGroup("provenance");
  if (!g) return tl::unexpected(g.error());
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("tool", p.tool));
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("version", p.version));
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("git_revision", p.git_revision));
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("command_line", p.command_line));
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("config_toml", p.config_toml));
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("seeds", p.SeedsString()));
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("created_utc", p.created_utc));
  return g->SetAttribute("host", p.host);
}

Result<Provenance> ReadProvenance(const H5Group& parent) {
  auto g = parent.OpenGroup("provenance");
  if (!g) return tl::unexpected(g.error());
  Provenance p;
  auto get = [&](const char* name, std::string* out) -> Status {
    auto v = g->GetStringAttribute(name);
    if (!v) return tl::unexpected(v.error());
    *out = *v;
    return Ok();
  };
  SPLASH_RETURN_IF_ERROR(get("tool", &p.tool));
  SPLASH_RETURN_IF_ERROR(get("version", &p.version));
  SPLASH_RETURN_IF_ERROR(get("git_revision", &p.git_revision));
  SPLASH_RETURN_IF_ERROR(get("command_line", &p.command_line));
  SPLASH_RETURN_IF_ERROR(get("config_toml", &p.config_toml));
  SPLASH_RETURN_IF_ERROR(get("created_utc", &p.created_utc));
  SPLASH_RETURN_IF_ERROR(get("host", &p.host));
  std::string seeds;
  SPLASH_RETURN_IF_ERROR(get("seeds", &seeds));
  size_t pos = 0;
  while (pos < seeds.size()) {
    size_t end = seeds.find(';', pos);
    if (end == std::string::npos) end = seeds.size();
    std::string kv = seeds.substr(pos, end - pos);
    size_t eq = kv.find('=');
    if (eq != std::string::npos) p.seeds[kv.substr(0, eq)] = std::stoull(kv.substr(eq + 1));
    pos = end + 1;
  }
  return p;
}

}  // namespace splash::core

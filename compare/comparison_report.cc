#include "compare/comparison_report.h"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <sstream>
#include <vector>

#include "core/atomic_file.h"

namespace splash::compare {
namespace {

namespace fs = std::filesystem;

std::string F(double v, const char* spec = "{:.4g}") {
  return std::isfinite(v) ? fmt::format(fmt::runtime(spec), v) : std::string("n/a");
}

std::string HtmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else
      o += c;
  }
  return o;
}

struct Figure {
  std::string path, caption;  // path relative to the report's folder
};

// The gamma figure first, then (with DEM cases) the P^coll figure and the four profile figures
// of each density ratio, in the order of the cases.
std::vector<Figure> ReportFigures(const Comparison& c) {
  std::vector<Figure> figs = {
      {"gamma_vs_theta.png",
       "gamma(13d ± 5d), the net production rate of vertical fluctuation energy per unit mass in "
       "the window 8-18 d above the bed, against Theta/Theta_t: one series per sand (PTV, "
       "number-weighted) and the DEM (mass- and number-weighted), with 95 % time-block "
       "bootstrap-t intervals. Hollow points are flagged (see the tables)."}};
  if (c.dem.empty()) return figs;
  figs.push_back({"dem_figures/p_coll_vs_theta.png",
                  "P^coll, the fraction of fluctuation energy dissipated in collisions (rather "
                  "than by drag), for each DEM regime, over the whole column (solid, +- 2 block "
                  "SE: the reference paper's integral) and over z - z0 >= -4 d (dashed)."});
  std::map<double, bool> seen;
  for (const DemCaseRow& r : c.dem) {
    if (seen[r.s]) continue;
    seen[r.s] = true;
    const std::string pre = fmt::format("dem_figures/s{:g}_", r.s);
    const std::string reg = fmt::format("{} (s = {:g})", r.s >= 100 ? "saltation" : "bedload", r.s);
    figs.push_back({pre + "fig1_dissipation.png",
                    reg + ": collisional and drag dissipation profiles (the paper's Figure 1)."});
    figs.push_back({pre + "fig2_heat_flux.png", reg + ": granular heat flux, its contact part, and "
                                                      "the granular temperature (Figure 2)."});
    figs.push_back(
        {pre + "fig3_velocity.png", reg + ": <v_x>/sqrt(T) and the shear ratio R (Figure 3)."});
    figs.push_back({pre + "fig4_anisotropy.png",
                    reg + ": T_xx/T_zz and gamma(z) beside P(>z)/M(>z) (Figure 4)."});
  }
  return figs;
}

std::string PointsMarkdown(const Comparison& c) {
  std::string pts =
      "| series | run / case | Theta/Theta_t | gamma/(g~ U) [95 %] | gamma [95 %] | "
      "samples | tracks | blocks | flag / notes |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const ComparePoint& p : c.points) {
    pts +=
        fmt::format("| {} | {} | {} | {} [{}, {}] | {} [{}, {}] {} | {} | {} | {} | {}{} |\n",
                    p.series, p.name, F(p.theta_ratio, "{:.3g}"), F(p.gamma_dimensionless),
                    F(p.lo_dimensionless), F(p.hi_dimensionless), F(p.gamma), F(p.lo), F(p.hi),
                    p.unit, p.samples, p.tracks, p.blocks, p.flagged ? "**FLAGGED** " : "", p.note);
  }
  return pts;
}

// Empty without tracked runs.
std::string TrackingMarkdown(const Comparison& c) {
  if (c.tracking.empty()) return "";
  std::string trk =
      "| run | frames | detections/frame | tracks (kept) | links (gap links) | samples (flagged) "
      "| median sigma_vz (m/s) |\n|---|---|---|---|---|---|---|\n";
  for (const TrackingQuality& q : c.tracking) {
    if (!q.available) {
      trk += fmt::format("| {} | (given as a samples file: no tracking record) ||||||\n", q.name);
      continue;
    }
    trk +=
        fmt::format("| {} | {} | {:.1f} | {} ({}) | {} ({}) | {} ({}) | {} |\n", q.name, q.frames,
                    q.frames > 0 ? double(q.detections) / q.frames : 0.0, q.tracks, q.tracks_kept,
                    q.links, q.gap_links, q.samples, q.flagged, F(q.median_sigma_vz, "{:.3g}"));
  }
  return trk;
}

// Empty without DEM cases.
std::string DemMarkdown(const Comparison& c) {
  if (c.dem.empty()) return "";
  std::string dem =
      "| case | s | Theta/Theta_t | steady | sustained | T1 | T2 | T3 | E1* | E2* | E2[c]* | "
      "P^coll (whole column) | P^coll (z >= -4 d) | T_xx/T_zz (0-2 d) | health |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const DemCaseRow& r : c.dem) {
    dem += fmt::format(
        "| {} | {:g} | {:.3g} | {} | {} | {:.2f} % | {:.2f} % | {:.2f} % | {:.1f} % | {:.1f} % | "
        "{:.1f} % | {:.3f} ± {:.3f} | {:.3f} ± {:.3f} | {:.2f} | {} |\n",
        r.name, r.s, r.theta_ratio, r.steady ? "yes" : "**no**", r.sustained ? "yes" : "**no**",
        100 * r.t1_error, 100 * r.t2_error, 100 * r.stress_closure_error, 100 * r.e1_excess,
        100 * r.e2_excess, 100 * r.e2c_excess, r.p_coll_all, 2 * r.p_coll_all_se,
        r.p_coll_above_minus4, 2 * r.p_coll_above_minus4_se, r.anisotropy_near_bed,
        r.closure_ok && r.steady ? "ok" : "**FLAGGED**");
  }
  dem +=
      "\nT1, T2, T3: momentum identities (model.md 6.7), tolerance 2 %; E1*, E2*, E2[c]*: "
      "energy closures beyond 3 block standard errors (model.md 6.8), over the peak flux, "
      "tolerance 5 %. "
      "P^coll ± 2 block SE: the whole column is the reference paper's integral (compare it "
      "with its 45-55 % in saltation), z >= -4 d the range its figures plot.\n";
  return dem;
}

struct ReportTables {
  std::string points, tracking, dem;  // Markdown; tracking and dem may be empty
};

std::string WrittenBy(const core::Provenance& provenance) {
  return fmt::format("Written by {} {} (git {}), {}.", provenance.tool, provenance.version,
                     provenance.git_revision, provenance.created_utc);
}

std::string Markdown(const std::string& title, const core::Provenance& provenance,
                     const std::vector<Figure>& figs, const ReportTables& t) {
  std::string md = fmt::format("# {}\n\n", title.empty() ? "splash comparison" : title);
  md += WrittenBy(provenance) + "\n\n";
  md += "## gamma against Theta/Theta_t\n\n![gamma](gamma_vs_theta.png)\n\n" + figs[0].caption +
        "\n\n" + t.points + "\n";
  if (!t.tracking.empty()) md += "## Tracking quality per run\n\n" + t.tracking + "\n";
  if (!t.dem.empty()) {
    md += "## DEM cases: steadiness and closure health\n\n" + t.dem + "\n";
    for (size_t i = 1; i < figs.size(); ++i) {
      md += fmt::format("![{}]({})\n\n{}\n\n", figs[i].path, figs[i].path, figs[i].caption);
    }
  }
  return md;
}

std::string Html(const fs::path& dir, const std::string& title, const core::Provenance& provenance,
                 const std::vector<Figure>& figs, const ReportTables& t) {
  std::string html =
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" + HtmlEscape(title) +
      "</title>\n<style>body{font-family:sans-serif;max-width:1250px;margin:auto;background:#fff}"
      "table{border-collapse:collapse;margin:1em 0;font-size:90%}td,th{border:1px solid #999;"
      "padding:3px 6px}th{background:#eee}img{max-width:100%;border:1px solid #ddd}"
      "figure{margin:1.5em 0}</style></head><body>\n";
  html += "<h1>" + HtmlEscape(title.empty() ? "splash comparison" : title) + "</h1>\n";
  html += "<p>" + HtmlEscape(WrittenBy(provenance)) + "</p>\n";
  auto figure = [&](const Figure& f) {
    const std::string data = core::ReadWholeFile(dir / f.path).value_or("");
    return "<figure><img alt=\"" + HtmlEscape(f.path) + "\" src=\"data:image/png;base64," +
           Base64(data) + "\"><figcaption>" + HtmlEscape(f.caption) + "</figcaption></figure>\n";
  };
  html +=
      "<h2>gamma against Theta/Theta_t</h2>\n" + figure(figs[0]) + MarkdownTableToHtml(t.points);
  if (!t.tracking.empty()) {
    html += "<h2>Tracking quality per run</h2>\n" + MarkdownTableToHtml(t.tracking);
  }
  if (!t.dem.empty()) {
    html += "<h2>DEM cases: steadiness and closure health</h2>\n" + MarkdownTableToHtml(t.dem);
    for (size_t i = 1; i < figs.size(); ++i) {
      if (fs::exists(dir / figs[i].path)) html += figure(figs[i]);
    }
  }
  return html + "</body></html>\n";
}

}  // namespace

core::Status WriteComparisonReport(const fs::path& dir, const std::string& title,
                                   const Comparison& c, const core::Provenance& provenance) {
  const std::vector<Figure> figs = ReportFigures(c);
  const ReportTables tables{PointsMarkdown(c), TrackingMarkdown(c), DemMarkdown(c)};
  SPLASH_RETURN_IF_ERROR(
      core::WriteTextAtomically(dir / "report.md", Markdown(title, provenance, figs, tables)));
  return core::WriteTextAtomically(dir / "report.html", Html(dir, title, provenance, figs, tables));
}

std::string MarkdownTableToHtml(const std::string& tab) {
  std::string h = "<table>\n";
  std::istringstream in(tab);
  std::string line;
  int row = 0;
  while (std::getline(in, line)) {
    if (line.rfind("|", 0) != 0) {
      if (!line.empty()) h += "</table>\n<p>" + HtmlEscape(line) + "</p>\n<table>\n";
      continue;
    }
    if (line.find("|---") == 0) continue;
    std::vector<std::string> cells;
    size_t a = 1;
    while (a < line.size()) {
      const size_t b = line.find('|', a);
      if (b == std::string::npos) break;
      cells.push_back(line.substr(a, b - a));
      a = b + 1;
    }
    h += "<tr>";
    for (std::string cell : cells) {
      std::string s = HtmlEscape(cell);
      for (size_t p; (p = s.find("**")) != std::string::npos;) s.replace(p, 2, "");
      h += row == 0 ? "<th>" + s + "</th>" : "<td>" + s + "</td>";
    }
    h += "</tr>\n";
    ++row;
  }
  return h + "</table>\n";
}

std::string Base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) |
                       (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += t[v & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += i + 1 < in.size() ? t[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace splash::compare

#include "compare/comparison.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "compare/gamma_estimator.h"
#include "core/atomic_file.h"
#include "core/hdf5_file.h"
#include "core/plot.h"
#include "core/samples.h"
#include "core/table.h"

namespace splash::compare {
namespace {

namespace fs = std::filesystem;
using core::ErrorCode;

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

}  // namespace

core::Result<Comparison> BuildComparison(const std::vector<ExperimentInput>& experiments,
                                         const std::vector<fs::path>& dem_cases,
                                         const GammaOptions& gamma) {
  Comparison c;
  for (const ExperimentInput& e : experiments) {
    auto s = core::ReadSamples(e.samples);
    if (!s) return tl::unexpected(s.error());
    if (s->calibration.unit_system != "SI") {
      return core::Fail(ErrorCode::kData,
                        "run '{}' ({}): samples are in '{}' units; experiment runs must be SI "
                        "(mixed units: DEM cases go under [dem])",
                        e.run.name, e.samples.string(), s->calibration.unit_system);
    }
    GammaOptions g = gamma;
    g.weighting = Weighting::kNumber;
    auto est = EstimateGamma(*s, g);
    if (!est) {
      return core::Fail(est.error().code, "run '{}' ({}): {}", e.run.name, e.samples.string(),
                        est.error().message);
    }
    ComparePoint p;
    p.series = e.run.label;
    p.name = e.run.name;
    p.source = e.samples.string();
    const double ratio = e.run.u_star / e.run.u_star_t;
    p.theta_ratio = ratio * ratio;
    p.gamma = est->gamma;
    p.unit = s->calibration.gamma_unit();
    const double k = est->gamma != 0 ? est->gamma_dimensionless / est->gamma : NAN;
    if (est->time_block_t.available) {
      p.lo = est->time_block_t.lo;
      p.hi = est->time_block_t.hi;
    } else if (est->trajectory_t.available) {
      p.lo = est->trajectory_t.lo;
      p.hi = est->trajectory_t.hi;
      p.note = fmt::format("trajectory bootstrap-t interval (only {} time blocks)", est->n_blocks);
    }
    p.gamma_dimensionless = est->gamma_dimensionless;
    p.lo_dimensionless = p.lo * k;
    p.hi_dimensionless = p.hi * k;
    p.samples = static_cast<long>(est->n_samples);
    p.tracks = static_cast<long>(est->n_tracks);
    p.blocks = static_cast<long>(est->n_blocks);
    for (const std::string& w : est->warnings) {
      p.note += fmt::format("{}{}", p.note.empty() ? "" : "; ", w);
    }
    c.points.push_back(p);
    TrackingQuality q;
    q.name = e.run.name;
    if (!e.track_summary.empty() && fs::exists(e.track_summary)) {
      try {
        std::ifstream in(e.track_summary);
        const auto j = nlohmann::json::parse(in);
        q.frames = j.value("frames", 0L);
        q.detections = j.value("detections", 0L);
        q.tracks = j.value("tracks", 0L);
        q.tracks_kept = j.value("tracks_kept", 0L);
        q.samples = j.value("samples", 0L);
        // Keys of docs/formats/track.md.
        q.flagged = j.value("flagged_samples", 0L);
        if (j.contains("links") && j["links"].is_object()) {
          q.links = j["links"].value("links", 0L);
          q.gap_links = j["links"].value("gap_links", 0L);
        }
        auto ms = j.find("median_sigma_vz_m_s");
        q.median_sigma_vz = ms != j.end() && ms->is_number() ? ms->get<double>() : NAN;
        q.available = true;
      } catch (const std::exception& ex) {
        return core::Fail(ErrorCode::kData, "{}: unreadable tracking summary: {}",
                          e.track_summary.string(), ex.what());
      }
    }
    c.tracking.push_back(q);
  }
  for (const fs::path& dir : dem_cases) {
    auto row = ReadDemCase(dir, gamma);
    if (!row) return tl::unexpected(row.error());
    c.dem.push_back(*row);
    const bool bad = !(row->steady && row->closure_ok);
    std::string why;
    if (!row->steady) why = "not steady";
    if (!row->closure_ok) why += std::string(why.empty() ? "" : ", ") + "closure failed";
    for (int w = 0; w < 2; ++w) {
      ComparePoint p;
      p.model = true;
      p.series = w == 0 ? "DEM, mass-weighted" : "DEM, number-weighted";
      p.name = row->name;
      p.source = row->dir;
      p.theta_ratio = row->theta_ratio;
      p.unit = "U^3/d";
      p.gamma = w == 0 ? row->gamma_mass : row->gamma_number;
      p.lo = w == 0 ? row->gamma_mass_lo : row->gamma_number_lo;
      p.hi = w == 0 ? row->gamma_mass_hi : row->gamma_number_hi;
      p.gamma_dimensionless =
          w == 0 ? row->gamma_dimensionless_mass : row->gamma_dimensionless_number;
      const double k = p.gamma != 0 ? p.gamma_dimensionless / p.gamma : NAN;
      p.lo_dimensionless = p.lo * k;
      p.hi_dimensionless = p.hi * k;
      p.samples = row->gamma_samples;
      p.blocks = row->gamma_blocks;
      p.flagged = bad;
      p.note = why;
      // The row's notes that concern this weighting (they start with "mass" or "number").
      const std::string other = w == 0 ? "number" : "mass";
      for (size_t a = 0; a < row->note.size();) {
        size_t b = row->note.find("; ", a);
        if (b == std::string::npos) b = row->note.size();
        const std::string part = row->note.substr(a, b - a);
        if (part.rfind(other, 0) != 0)
          p.note += fmt::format("{}{}", p.note.empty() ? "" : "; ", part);
        a = b + 2;
      }
      c.points.push_back(p);
    }
  }
  return c;
}

core::Status WriteComparison(const fs::path& dir, const std::string& title, const Comparison& c,
                             const core::Provenance& provenance) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    return core::Fail(ErrorCode::kIo, "{}: cannot create folder: {}", dir.string(), ec.message());
  // The figure: one series per sand and per DEM weighting.
  core::PlotPanel panel;
  panel.title = "#gg(13d ± 5d) with 95 % intervals (hollow: DEM case not steady or closure failed)";
  panel.x_label = "#gH/#gH#dt#u";
  panel.y_label = "#gg / (g~ √((s-1) g d))";
  panel.y_zero_lines = {0};
  panel.x_zero_lines = {1};
  panel.legend_position = core::LegendPosition::kTopLeft;
  std::vector<std::string> order;
  std::map<std::string, std::vector<const ComparePoint*>> by_series;
  for (const ComparePoint& p : c.points) {
    if (!by_series.count(p.series)) order.push_back(p.series);
    by_series[p.series].push_back(&p);
  }
  int colour = 0;
  for (const std::string& s : order) {
    auto pts = by_series[s];
    std::sort(pts.begin(), pts.end(), [](const ComparePoint* a, const ComparePoint* b) {
      return a->theta_ratio < b->theta_ratio;
    });
    core::PlotSeries ps;
    ps.label = s;
    ps.colour = colour++ % static_cast<int>(core::kPlotPalette.size());
    ps.style = pts.front()->model ? core::PlotSeries::Style::kLinePoints
                                  : core::PlotSeries::Style::kPoints;
    if (s.find("number") != std::string::npos) ps.line_style = 2;
    for (const ComparePoint* p : pts) {
      ps.x.push_back(p->theta_ratio);
      ps.y.push_back(p->gamma_dimensionless);
      ps.y_lo.push_back(p->lo_dimensionless);
      ps.y_hi.push_back(p->hi_dimensionless);
      ps.hollow.push_back(p->flagged);
    }
    bool any = false;
    for (double v : ps.y) any = any || std::isfinite(v);
    if (any) panel.series.push_back(std::move(ps));
  }
  if (panel.series.empty()) {
    return core::Fail(ErrorCode::kData,
                      "no point has a gamma estimate (no samples in the 8-18 d window anywhere)");
  }
  core::FigureOptions fo;
  fo.formats = {"png", "svg", "pdf"};
  fo.title = title;
  SPLASH_RETURN_IF_ERROR(core::WriteFigure(dir / "gamma_vs_theta", fo, std::span(&panel, 1)));
  if (!c.dem.empty()) SPLASH_RETURN_IF_ERROR(WriteDemCaseFigures(c.dem, dir / "dem_figures"));

  // Tables.
  core::Table t;
  auto add = [&](const char* name, const char* unit, auto get, bool integer = false) {
    auto& col = t.AddColumn(name, unit, integer);
    for (const ComparePoint& p : c.points) col.values.push_back(static_cast<double>(get(p)));
  };
  add(
      "model", "1", [](const ComparePoint& p) { return p.model ? 1 : 0; }, true);
  add("theta_over_theta_t", "1", [](const ComparePoint& p) { return p.theta_ratio; });
  add("gamma_dimensionless", "1", [](const ComparePoint& p) { return p.gamma_dimensionless; });
  add("gamma_dimensionless_lo", "1", [](const ComparePoint& p) { return p.lo_dimensionless; });
  add("gamma_dimensionless_hi", "1", [](const ComparePoint& p) { return p.hi_dimensionless; });
  add("gamma", "native", [](const ComparePoint& p) { return p.gamma; });
  add("gamma_lo", "native", [](const ComparePoint& p) { return p.lo; });
  add("gamma_hi", "native", [](const ComparePoint& p) { return p.hi; });
  add(
      "samples", "1", [](const ComparePoint& p) { return p.samples; }, true);
  add(
      "tracks", "1", [](const ComparePoint& p) { return p.tracks; }, true);
  add(
      "blocks", "1", [](const ComparePoint& p) { return p.blocks; }, true);
  add(
      "flagged", "1", [](const ComparePoint& p) { return p.flagged ? 1 : 0; }, true);
  std::string csv;
  for (const std::string& l : provenance.ToCsvComments()) csv += fmt::format("# {}\n", l);
  csv += "# units: series=,name=,gamma_unit=";
  for (const auto& col : t.columns()) csv += fmt::format(",{}={}", col.name, col.unit);
  csv += ",note=\n# gamma, gamma_lo, gamma_hi are in the unit of the gamma_unit column\n";
  csv += "series,name,gamma_unit";
  for (const auto& col : t.columns()) csv += fmt::format(",{}", col.name);
  csv += ",note\n";
  for (size_t i = 0; i < c.points.size(); ++i) {
    const ComparePoint& p = c.points[i];
    csv += fmt::format("\"{}\",\"{}\",{}", p.series, p.name, p.unit);
    for (const auto& col : t.columns()) {
      const double v = col.values[i];
      csv += !std::isfinite(v) ? std::string(",nan")
             : col.integer     ? fmt::format(",{}", static_cast<long>(v))
                               : fmt::format(",{:.10g}", v);
    }
    std::string note = p.note;
    for (char& ch : note) {
      if (ch == '"' || ch == '\n') ch = '\'';
    }
    csv += fmt::format(",\"{}\"\n", note);
  }
  SPLASH_RETURN_IF_ERROR(core::WriteTextAtomically(dir / "compare_points.csv", csv));
  SPLASH_RETURN_IF_ERROR(
      core::WriteAtomically(dir / "compare_points.h5", [&](const fs::path& tmp) -> core::Status {
        auto f = core::H5File::Create(tmp);
        if (!f) return tl::unexpected(f.error());
        SPLASH_RETURN_IF_ERROR(f->root().SetAttribute("splash_format", "comparison"));
        SPLASH_RETURN_IF_ERROR(f->root().WriteTable("points", t));
        auto g = f->root().OpenGroup("points");
        if (!g) return tl::unexpected(g.error());
        std::vector<std::string> series, names, units, notes;
        for (const ComparePoint& p : c.points) {
          series.push_back(p.series);
          names.push_back(p.name);
          units.push_back(p.unit);
          notes.push_back(p.note);
        }
        SPLASH_RETURN_IF_ERROR(g->SetAttribute("series", series));
        SPLASH_RETURN_IF_ERROR(g->SetAttribute("names", names));
        SPLASH_RETURN_IF_ERROR(g->SetAttribute("gamma_units", units));
        SPLASH_RETURN_IF_ERROR(g->SetAttribute("notes", notes));
        SPLASH_RETURN_IF_ERROR(core::WriteProvenance(f->root(), provenance));
        return f->Close();
      }));

  // Report: Markdown with relative images, HTML with the images embedded.
  struct Figure {
    std::string path, caption;
  };
  std::vector<Figure> figs = {
      {"gamma_vs_theta.png",
       "gamma(13d ± 5d), the net production rate of vertical fluctuation energy per unit mass in "
       "the window 8-18 d above the bed, against Theta/Theta_t: one series per sand (PTV, "
       "number-weighted) and the DEM (mass- and number-weighted), with 95 % time-block "
       "bootstrap-t intervals. Hollow points are flagged (see the tables)."}};
  if (!c.dem.empty()) {
    figs.push_back({"dem_figures/p_coll_vs_theta.png",
                    "P^coll, the fraction of fluctuation energy dissipated in collisions (rather "
                    "than by drag), for each DEM regime, over the whole column (solid, +- 2 block "
                    "SE: the reference paper's integral) and over z - z0 >= -4 d (dashed)."});
    std::map<double, bool> seen;
    for (const DemCaseRow& r : c.dem) {
      if (seen[r.s]) continue;
      seen[r.s] = true;
      const std::string pre = fmt::format("dem_figures/s{:g}_", r.s);
      const std::string reg =
          fmt::format("{} (s = {:g})", r.s >= 100 ? "saltation" : "bedload", r.s);
      figs.push_back({pre + "fig1_dissipation.png",
                      reg + ": collisional and drag dissipation profiles (the paper's Figure 1)."});
      figs.push_back({pre + "fig2_heat_flux.png",
                      reg + ": granular heat flux, its contact part, and the granular "
                            "temperature (Figure 2)."});
      figs.push_back(
          {pre + "fig3_velocity.png", reg + ": <v_x>/sqrt(T) and the shear ratio R (Figure 3)."});
      figs.push_back({pre + "fig4_anisotropy.png",
                      reg + ": T_xx/T_zz and gamma(z) beside P(>z)/M(>z) (Figure 4)."});
    }
  }
  std::string md = fmt::format("# {}\n\n", title.empty() ? "splash comparison" : title);
  md += fmt::format("Written by {} {} (git {}), {}.\n\n", provenance.tool, provenance.version,
                    provenance.git_revision, provenance.created_utc);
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
  std::string trk;
  if (!c.tracking.empty()) {
    trk =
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
  }
  std::string dem;
  if (!c.dem.empty()) {
    dem =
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
  }
  md += "## gamma against Theta/Theta_t\n\n![gamma](gamma_vs_theta.png)\n\n" + figs[0].caption +
        "\n\n" + pts + "\n";
  if (!trk.empty()) md += "## Tracking quality per run\n\n" + trk + "\n";
  if (!dem.empty()) {
    md += "## DEM cases: steadiness and closure health\n\n" + dem + "\n";
    for (size_t i = 1; i < figs.size(); ++i) {
      md += fmt::format("![{}]({})\n\n{}\n\n", figs[i].path, figs[i].path, figs[i].caption);
    }
  }
  SPLASH_RETURN_IF_ERROR(core::WriteTextAtomically(dir / "report.md", md));

  // HTML: the same content, tables converted, figures as data URIs.
  auto md_table_to_html = [](const std::string& tab) {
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
  };
  std::string html =
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" + HtmlEscape(title) +
      "</title>\n<style>body{font-family:sans-serif;max-width:1250px;margin:auto;background:#fff}"
      "table{border-collapse:collapse;margin:1em 0;font-size:90%}td,th{border:1px solid #999;"
      "padding:3px 6px}th{background:#eee}img{max-width:100%;border:1px solid #ddd}"
      "figure{margin:1.5em 0}</style></head><body>\n";
  html += "<h1>" + HtmlEscape(title.empty() ? "splash comparison" : title) + "</h1>\n";
  html +=
      "<p>" +
      HtmlEscape(fmt::format("Written by {} {} (git {}), {}.", provenance.tool, provenance.version,
                             provenance.git_revision, provenance.created_utc)) +
      "</p>\n";
  auto figure = [&](const Figure& f) {
    const std::string data = core::ReadWholeFile(dir / f.path).value_or("");
    return "<figure><img alt=\"" + HtmlEscape(f.path) + "\" src=\"data:image/png;base64," +
           Base64(data) + "\"><figcaption>" + HtmlEscape(f.caption) + "</figcaption></figure>\n";
  };
  html += "<h2>gamma against Theta/Theta_t</h2>\n" + figure(figs[0]) + md_table_to_html(pts);
  if (!trk.empty()) html += "<h2>Tracking quality per run</h2>\n" + md_table_to_html(trk);
  if (!dem.empty()) {
    html += "<h2>DEM cases: steadiness and closure health</h2>\n" + md_table_to_html(dem);
    for (size_t i = 1; i < figs.size(); ++i) {
      if (fs::exists(dir / figs[i].path)) html += figure(figs[i]);
    }
  }
  html += "</body></html>\n";
  return core::WriteTextAtomically(dir / "report.html", html);
}

}  // namespace splash::compare

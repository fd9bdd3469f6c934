#include "compare/comparison.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "compare/comparison_report.h"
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

// The figure: one series per sand and per DEM weighting, in the order the points come.
core::Status WriteGammaFigure(const fs::path& dir, const std::string& title, const Comparison& c) {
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
  return core::WriteFigure(dir / "gamma_vs_theta", fo, std::span(&panel, 1));
}

// The numeric columns of compare_points (the text columns are written beside them).
core::Table PointsTable(const Comparison& c) {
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
  return t;
}

// compare_points.csv: provenance comments, a units line, then series, name, gamma_unit, the
// table's columns and the note (quotes and newlines in notes become single quotes).
core::Status WritePointsCsv(const fs::path& dir, const Comparison& c, const core::Table& t,
                            const core::Provenance& provenance) {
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
  return core::WriteTextAtomically(dir / "compare_points.csv", csv);
}

// compare_points.h5: the table as group "points", its text columns as attributes.
core::Status WritePointsH5(const fs::path& dir, const Comparison& c, const core::Table& t,
                           const core::Provenance& provenance) {
  return core::WriteAtomically(dir / "compare_points.h5", [&](const fs::path& tmp) -> core::Status {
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
  });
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
  SPLASH_RETURN_IF_ERROR(WriteGammaFigure(dir, title, c));
  if (!c.dem.empty()) SPLASH_RETURN_IF_ERROR(WriteDemCaseFigures(c.dem, dir / "dem_figures"));
  const core::Table t = PointsTable(c);
  SPLASH_RETURN_IF_ERROR(WritePointsCsv(dir, c, t, provenance));
  SPLASH_RETURN_IF_ERROR(WritePointsH5(dir, c, t, provenance));
  return WriteComparisonReport(dir, title, c, provenance);
}

}  // namespace splash::compare

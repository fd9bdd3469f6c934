#include "compare/dem_cases.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "compare/gamma_estimator.h"
#include "core/atomic_file.h"
#include "core/hdf5_file.h"
#include "core/plot.h"
#include "core/samples.h"
#include "sim/dem_figures.h"

namespace splash::compare {
namespace {

namespace fs = std::filesystem;
using core::ErrorCode;

double Num(const nlohmann::json& j, const char* key) {
  auto it = j.find(key);
  if (it == j.end() || it->is_null()) return NAN;
  if (it->is_object()) return Num(*it, "value");
  return it->is_number() ? it->get<double>() : NAN;
}

}  // namespace

core::Result<DemCaseRow> ReadDemCase(const fs::path& dir, const GammaOptions& gamma,
                                     const DemCaseTolerances& tol) {
  const fs::path sj = dir / "summary.json";
  if (!fs::exists(sj)) {
    return core::Fail(ErrorCode::kData,
                      "{}: no summary.json (the case has not finished; resume it)", dir.string());
  }
  nlohmann::json j;
  try {
    std::ifstream in(sj);
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    return core::Fail(ErrorCode::kData, "{}: unreadable JSON: {}", sj.string(), e.what());
  }
  for (const char* key :
       {"s", "Re", "theta", "theta_t", "Q", "M", "steady_state", "energy_balance"}) {
    if (!j.contains(key))
      return core::Fail(ErrorCode::kData, "{}: missing field '{}'", sj.string(), key);
  }
  DemCaseRow r;
  r.dir = dir.string();
  r.name = dir.filename().string();
  if (r.name.empty()) r.name = dir.parent_path().filename().string();
  r.s = Num(j, "s");
  r.Re = Num(j, "Re");
  r.theta = Num(j, "theta");
  r.theta_t = Num(j, "theta_t");
  r.theta_ratio = r.theta_t > 0 ? r.theta / r.theta_t : NAN;
  r.particles = static_cast<long>(Num(j, "particles"));
  r.time = Num(j, "time");
  r.Q = Num(j, "Q");
  r.Q_se = Num(j["Q"], "se");
  r.M = Num(j, "M");
  r.M_se = Num(j["M"], "se");
  const auto& ss = j["steady_state"];
  const auto& eb = j["energy_balance"];
  r.steady = ss.value("steady", false);
  r.t1_error = Num(ss, "method_of_planes_T1_max_error");
  r.t2_error = Num(ss, "method_of_planes_T2_max_error");
  r.e1_excess = Num(eb, "E1_residual_beyond_3se");
  r.e2_excess = Num(eb, "E2_residual_beyond_3se");
  r.e2c_excess = Num(eb, "E2c_residual_beyond_3se");
  r.gamma_mass_run_se = Num(eb, "gamma_13d_mass_weighted_se");
  r.p_coll_above_minus4_se = Num(eb, "P_coll_above_minus_4d_se");
  r.stress_closure_error = Num(ss, "stress_closure_max_relative_error");
  r.p_coll_above_minus4 = Num(eb, "P_coll_above_minus_4d");
  r.p_coll_all = Num(eb, "P_coll_whole_range");
  r.p_coll_all_se = Num(eb, "P_coll_whole_range_se");
  r.e1_residual = Num(eb, "E1_residual_over_peak");
  r.e2_residual = Num(eb, "E2_residual_over_peak");
  r.anisotropy_near_bed = Num(eb, "Txx_over_Tzz_0_2d_above_bed");
  r.gamma_mass_run = Num(eb, "gamma_13d_mass_weighted");
  r.gamma_number_run = Num(eb, "gamma_13d_number_weighted");
  r.sustained = j.value("transport_sustained", r.Q > 0);
  r.closure_ok = r.t1_error <= tol.t1 && r.t2_error <= tol.t1 &&
                 r.stress_closure_error <= tol.stress && r.e1_excess <= tol.e1 &&
                 r.e2_excess <= tol.e2 && r.e2c_excess <= tol.e2;

  r.gamma_mass = r.gamma_mass_lo = r.gamma_mass_hi = NAN;
  r.gamma_number = r.gamma_number_lo = r.gamma_number_hi = NAN;
  r.gamma_dimensionless_mass = r.gamma_dimensionless_number = NAN;
  auto samples = core::ReadSamples(dir / "samples.h5");
  if (!samples) {
    r.note = fmt::format("no gamma interval: {}", samples.error().message);
    return r;
  }
  for (Weighting w : {Weighting::kMass, Weighting::kNumber}) {
    GammaOptions g = gamma;
    g.weighting = w;
    auto est = EstimateGamma(*samples, g);
    const char* wn = w == Weighting::kMass ? "mass" : "number";
    if (!est) {
      r.note += fmt::format("{}{}-weighted gamma: {}", r.note.empty() ? "" : "; ", wn,
                            est.error().message);
      continue;
    }
    // The time-block interval; with 3 or fewer time blocks (short runs: one saltation hop can
    // last hundreds of d/U) the trajectory interval, said so in the note.
    const bool fallback = !est->time_block_t.available && est->trajectory_t.available;
    const Interval& iv = fallback ? est->trajectory_t : est->time_block_t;
    if (fallback) {
      r.note += fmt::format("{}{}: trajectory bootstrap-t interval (only {} time blocks)",
                            r.note.empty() ? "" : "; ", wn, est->n_blocks);
    }
    if (w == Weighting::kMass) {
      r.gamma_mass = est->gamma;
      r.gamma_mass_lo = iv.available ? iv.lo : NAN;
      r.gamma_mass_hi = iv.available ? iv.hi : NAN;
      r.gamma_dimensionless_mass = est->gamma_dimensionless;
    } else {
      r.gamma_number = est->gamma;
      r.gamma_number_lo = iv.available ? iv.lo : NAN;
      r.gamma_number_hi = iv.available ? iv.hi : NAN;
      r.gamma_dimensionless_number = est->gamma_dimensionless;
    }
    r.gamma_samples = static_cast<long>(est->n_samples);
    r.gamma_blocks = static_cast<long>(est->n_blocks);
    for (const std::string& wmsg : est->warnings) {
      r.note += fmt::format("{}{}: {}", r.note.empty() ? "" : "; ", wn, wmsg);
    }
  }
  return r;
}

core::Table DemCaseTable(const std::vector<DemCaseRow>& rows) {
  core::Table t;
  auto add = [&](const char* name, const char* unit, auto get, bool integer = false) {
    auto& c = t.AddColumn(name, unit, integer);
    for (const DemCaseRow& r : rows) c.values.push_back(static_cast<double>(get(r)));
  };
  add("s", "1", [](const DemCaseRow& r) { return r.s; });
  add("Re", "1", [](const DemCaseRow& r) { return r.Re; });
  add("theta", "1", [](const DemCaseRow& r) { return r.theta; });
  add("theta_t", "1", [](const DemCaseRow& r) { return r.theta_t; });
  add("theta_over_theta_t", "1", [](const DemCaseRow& r) { return r.theta_ratio; });
  add(
      "particles", "1", [](const DemCaseRow& r) { return r.particles; }, true);
  add("time", "d/U", [](const DemCaseRow& r) { return r.time; });
  add("Q", "rho_p d U", [](const DemCaseRow& r) { return r.Q; });
  add("Q_se", "rho_p d U", [](const DemCaseRow& r) { return r.Q_se; });
  add("M", "rho_p d", [](const DemCaseRow& r) { return r.M; });
  add("M_se", "rho_p d", [](const DemCaseRow& r) { return r.M_se; });
  add("P_coll_whole_range", "1", [](const DemCaseRow& r) { return r.p_coll_all; });
  add("P_coll_whole_range_se", "1", [](const DemCaseRow& r) { return r.p_coll_all_se; });
  add("P_coll_above_minus_4d", "1", [](const DemCaseRow& r) { return r.p_coll_above_minus4; });
  add("P_coll_above_minus_4d_se", "1",
      [](const DemCaseRow& r) { return r.p_coll_above_minus4_se; });
  add("Txx_over_Tzz_near_bed", "1", [](const DemCaseRow& r) { return r.anisotropy_near_bed; });
  add("gamma_mass", "U^3/d", [](const DemCaseRow& r) { return r.gamma_mass; });
  add("gamma_mass_lo", "U^3/d", [](const DemCaseRow& r) { return r.gamma_mass_lo; });
  add("gamma_mass_hi", "U^3/d", [](const DemCaseRow& r) { return r.gamma_mass_hi; });
  add("gamma_number", "U^3/d", [](const DemCaseRow& r) { return r.gamma_number; });
  add("gamma_number_lo", "U^3/d", [](const DemCaseRow& r) { return r.gamma_number_lo; });
  add("gamma_number_hi", "U^3/d", [](const DemCaseRow& r) { return r.gamma_number_hi; });
  add("gamma_dimensionless_mass", "1",
      [](const DemCaseRow& r) { return r.gamma_dimensionless_mass; });
  add("gamma_dimensionless_number", "1",
      [](const DemCaseRow& r) { return r.gamma_dimensionless_number; });
  add(
      "gamma_samples", "1", [](const DemCaseRow& r) { return r.gamma_samples; }, true);
  add(
      "gamma_blocks", "1", [](const DemCaseRow& r) { return r.gamma_blocks; }, true);
  add("gamma_mass_run", "U^3/d", [](const DemCaseRow& r) { return r.gamma_mass_run; });
  add("gamma_mass_run_se", "U^3/d", [](const DemCaseRow& r) { return r.gamma_mass_run_se; });
  add("T1_max_error", "1", [](const DemCaseRow& r) { return r.t1_error; });
  add("T2_max_error", "1", [](const DemCaseRow& r) { return r.t2_error; });
  add("stress_closure_max_error", "1", [](const DemCaseRow& r) { return r.stress_closure_error; });
  add("E1_residual", "1", [](const DemCaseRow& r) { return r.e1_residual; });
  add("E2_residual", "1", [](const DemCaseRow& r) { return r.e2_residual; });
  add("E1_residual_beyond_3se", "1", [](const DemCaseRow& r) { return r.e1_excess; });
  add("E2_residual_beyond_3se", "1", [](const DemCaseRow& r) { return r.e2_excess; });
  add("E2c_residual_beyond_3se", "1", [](const DemCaseRow& r) { return r.e2c_excess; });
  add(
      "steady", "1", [](const DemCaseRow& r) { return r.steady ? 1 : 0; }, true);
  add(
      "sustained", "1", [](const DemCaseRow& r) { return r.sustained ? 1 : 0; }, true);
  add(
      "closure_ok", "1", [](const DemCaseRow& r) { return r.closure_ok ? 1 : 0; }, true);
  return t;
}

core::Status WriteDemCaseTables(const std::vector<DemCaseRow>& rows, const fs::path& csv_path,
                                const fs::path& h5_path, const core::Provenance& provenance) {
  const core::Table t = DemCaseTable(rows);
  // CSV: name first, note last (quoted), numbers between, with a units row.
  std::string csv;
  for (const std::string& c : provenance.ToCsvComments()) csv += fmt::format("# {}\n", c);
  csv += "# units: name=";
  for (const auto& c : t.columns()) csv += fmt::format(",{}={}", c.name, c.unit);
  csv += ",note=\nname";
  for (const auto& c : t.columns()) csv += fmt::format(",{}", c.name);
  csv += ",note\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    csv += rows[i].name;
    for (const auto& c : t.columns()) {
      const double v = c.values[i];
      if (!std::isfinite(v)) {
        csv += ",nan";
      } else if (c.integer) {
        csv += fmt::format(",{}", static_cast<long>(v));
      } else {
        csv += fmt::format(",{:.10g}", v);
      }
    }
    std::string note = rows[i].note;
    for (char& ch : note) {
      if (ch == '"' || ch == '\n') ch = '\'';
    }
    csv += fmt::format(",\"{}\"\n", note);
  }
  SPLASH_RETURN_IF_ERROR(core::WriteTextAtomically(csv_path, csv));
  return core::WriteAtomically(h5_path, [&](const fs::path& tmp) -> core::Status {
    auto f = core::H5File::Create(tmp);
    if (!f) return tl::unexpected(f.error());
    SPLASH_RETURN_IF_ERROR(f->root().SetAttribute("splash_format", "dem_cases"));
    SPLASH_RETURN_IF_ERROR(f->root().WriteTable("cases", t));
    std::vector<std::string> names, notes, dirs;
    for (const DemCaseRow& r : rows) {
      names.push_back(r.name);
      notes.push_back(r.note);
      dirs.push_back(r.dir);
    }
    auto g = f->root().OpenGroup("cases");
    if (!g) return tl::unexpected(g.error());
    SPLASH_RETURN_IF_ERROR(g->SetAttribute("names", names));
    SPLASH_RETURN_IF_ERROR(g->SetAttribute("folders", dirs));
    SPLASH_RETURN_IF_ERROR(g->SetAttribute("notes", notes));
    SPLASH_RETURN_IF_ERROR(core::WriteProvenance(f->root(), provenance));
    return f->Close();
  });
}

core::Status WriteDemCaseFigures(const std::vector<DemCaseRow>& rows, const fs::path& dir) {
  if (rows.empty()) return core::Fail(ErrorCode::kInvalidArgument, "no case to plot");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    return core::Fail(ErrorCode::kIo, "{}: cannot create folder: {}", dir.string(), ec.message());
  std::map<double, std::vector<const DemCaseRow*>> by_s;
  for (const DemCaseRow& r : rows) by_s[r.s].push_back(&r);
  // Profile figures per regime.
  for (auto& [s, group] : by_s) {
    std::sort(group.begin(), group.end(), [](const DemCaseRow* a, const DemCaseRow* b) {
      return a->theta_ratio < b->theta_ratio;
    });
    std::vector<sim::ProfileCurve> curves;
    for (const DemCaseRow* r : group) {
      auto c = sim::ReadProfileCurve(fs::path(r->dir) / "dem.h5",
                                     fmt::format("#gH/#gH#dt#u = {:.3g}", r->theta_ratio));
      if (!c) return tl::unexpected(c.error());
      curves.push_back(std::move(*c));
    }
    sim::ProfileFigureOptions fo;
    fo.saltation = s >= 100;
    fo.title = fmt::format("{}, s = {:g}", s >= 100 ? "saltation" : "bedload", s);
    fo.prefix = fmt::format("s{:g}_", s);
    SPLASH_RETURN_IF_ERROR(sim::WriteProfileFigures(dir, curves, fo));
  }
  // Against Theta/Theta_t.
  auto series = [&](const std::vector<const DemCaseRow*>& g, const std::string& label, auto value,
                    auto lo, auto hi, int colour) {
    core::PlotSeries ps;
    ps.label = label;
    ps.colour = colour;
    ps.style = core::PlotSeries::Style::kLinePoints;
    for (const DemCaseRow* r : g) {
      ps.x.push_back(r->theta_ratio);
      ps.y.push_back(value(*r));
      ps.y_lo.push_back(lo(*r));
      ps.y_hi.push_back(hi(*r));
      ps.hollow.push_back(!(r->steady && r->closure_ok));
    }
    return ps;
  };
  core::PlotPanel pc, gm;
  pc.title = "collisional fraction of the dissipation";
  pc.x_label = "#gH/#gH#dt#u";
  pc.y_label = "P#ucoll#d";
  gm.title = "#gg(13d ± 5d)";
  gm.x_label = "#gH/#gH#dt#u";
  gm.y_label = "#gg / (g~ U)";
  gm.y_zero_lines = {0};
  int colour = 0;
  for (auto& [s, group] : by_s) {
    const std::string regime = s >= 100 ? "saltation" : "bedload";
    // The whole column is the paper's integral (model.md 6.6 revision 2): solid, with errors;
    // z - z0 >= -4 d dashed, as the secondary figure.
    pc.series.push_back(series(
        group, fmt::format("{} s = {:g}, whole column", regime, s),
        [](const DemCaseRow& r) { return r.p_coll_all; },
        [](const DemCaseRow& r) { return r.p_coll_all - 2 * r.p_coll_all_se; },
        [](const DemCaseRow& r) { return r.p_coll_all + 2 * r.p_coll_all_se; }, colour));
    auto upper = series(
        group, fmt::format("{} s = {:g}, z - z#d0#u ≥ -4 d", regime, s),
        [](const DemCaseRow& r) { return r.p_coll_above_minus4; },
        [](const DemCaseRow& r) { return r.p_coll_above_minus4 - 2 * r.p_coll_above_minus4_se; },
        [](const DemCaseRow& r) { return r.p_coll_above_minus4 + 2 * r.p_coll_above_minus4_se; },
        colour);
    upper.line_style = 2;
    pc.series.push_back(std::move(upper));
    // gamma in g~ U: the dimensionless value of the estimator.
    auto scale = [](const DemCaseRow& r, double v) {
      return r.gamma_mass != 0 && std::isfinite(r.gamma_mass)
                 ? v * r.gamma_dimensionless_mass / r.gamma_mass
                 : NAN;
    };
    bool any_gamma = false;
    for (const DemCaseRow* r : group) any_gamma = any_gamma || std::isfinite(r->gamma_mass);
    if (any_gamma) {
      gm.series.push_back(series(
          group, fmt::format("{} s = {:g}, mass-weighted", regime, s),
          [](const DemCaseRow& r) { return r.gamma_dimensionless_mass; },
          [&](const DemCaseRow& r) { return scale(r, r.gamma_mass_lo); },
          [&](const DemCaseRow& r) { return scale(r, r.gamma_mass_hi); }, colour));
      auto num = series(
          group, fmt::format("{} s = {:g}, number-weighted", regime, s),
          [](const DemCaseRow& r) { return r.gamma_dimensionless_number; },
          [](const DemCaseRow& r) {
            return r.gamma_number != 0
                       ? r.gamma_number_lo * r.gamma_dimensionless_number / r.gamma_number
                       : NAN;
          },
          [](const DemCaseRow& r) {
            return r.gamma_number != 0
                       ? r.gamma_number_hi * r.gamma_dimensionless_number / r.gamma_number
                       : NAN;
          },
          colour);
      num.line_style = 2;
      gm.series.push_back(std::move(num));
    }
    ++colour;
  }
  core::FigureOptions fo;
  fo.title = "DEM cases against #gH/#gH#dt#u (hollow: not steady or closure failed)";
  SPLASH_RETURN_IF_ERROR(core::WriteFigure(dir / "p_coll_vs_theta", fo, std::span(&pc, 1)));
  bool any = false;
  for (const auto& ps : gm.series) {
    for (double v : ps.y) any = any || std::isfinite(v);
  }
  if (any) SPLASH_RETURN_IF_ERROR(core::WriteFigure(dir / "gamma_vs_theta", fo, std::span(&gm, 1)));
  return core::Ok();
}

}  // namespace splash::compare

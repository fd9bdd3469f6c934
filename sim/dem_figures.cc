#include "sim/dem_figures.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/hdf5_file.h"
#include "core/plot.h"
#include "sim/energy_balance.h"

namespace splash::sim {
namespace {

using core::PlotPanel;
using core::PlotSeries;

const std::vector<double>& Col(const ProfileCurve& c, const std::string& name) {
  static const std::vector<double> empty;
  auto it = c.columns.find(name);
  return it == c.columns.end() ? empty : it->second;
}

// z - z0 of the highest height to show: the mass above falls below 1e-3 of its value at z0.
double AutoTop(const ProfileCurve& c) {
  const auto& z = Col(c, "z_above_bed");
  const auto& m = Col(c, "M_above");
  double m0 = 0;
  for (size_t k = 0; k < z.size() && k < m.size(); ++k) {
    if (z[k] >= 0) {
      m0 = m[k];
      break;
    }
  }
  double top = 5;
  for (size_t k = 0; k < z.size() && k < m.size(); ++k) {
    if (z[k] > 0 && m[k] >= 1e-3 * m0) top = std::max(top, z[k]);
  }
  return top;
}

// One series: the quantity `name` (horizontal) against height, +- se as horizontal bars.
PlotSeries Series(const ProfileCurve& c, const std::string& name, double z_lo, double z_hi,
                  const std::string& label, int colour, int line_style) {
  PlotSeries s;
  s.label = label;
  s.colour = colour;
  s.line_style = line_style;
  s.style = PlotSeries::Style::kLine;
  const auto& z = Col(c, "z_above_bed");
  const auto& v = Col(c, name);
  const auto& se = Col(c, name + "_se");
  for (size_t k = 0; k < z.size() && k < v.size(); ++k) {
    if (z[k] < z_lo || z[k] > z_hi) continue;
    s.y.push_back(z[k]);
    s.x.push_back(v[k]);
    const double e = k < se.size() && std::isfinite(se[k]) ? se[k] : 0.0;
    s.x_lo.push_back(std::isfinite(v[k]) ? v[k] - e : NAN);
    s.x_hi.push_back(std::isfinite(v[k]) ? v[k] + e : NAN);
  }
  if (!se.empty()) s.style = PlotSeries::Style::kLine;
  return s;
}

}  // namespace

ProfileCurve RunProfileCurve(const TransportRun& run, const TransportSummary& summary,
                             const std::string& label) {
  ProfileCurve c;
  c.label = label;
  const double s = run.options().s;
  const double g = 1.0 / s;
  const auto e = run.energy().Compute(g, run.exclusion_top());
  std::vector<EnergyBalance::Profiles> blocks;
  for (const EnergyBalance& b : run.EnergyBlocks())
    blocks.push_back(b.Compute(g, run.exclusion_top()));
  const auto se = BlockStandardErrors(blocks);
  std::vector<double> z(e.z.size());
  for (size_t k = 0; k < z.size(); ++k) z[k] = e.z[k] - summary.z0;
  c.columns["z_above_bed"] = z;
  for (const ProfileColumn& col : ProfileColumns()) {
    const double f = std::pow(s, col.plot_power);
    std::vector<double> v = e.*col.member, w = se.*col.member;
    for (double& x : v) x *= f;
    for (double& x : w) x *= f;
    c.columns[col.name] = std::move(v);
    c.columns[std::string(col.name) + "_se"] = std::move(w);
  }
  return c;
}

core::Result<ProfileCurve> ReadProfileCurve(const std::filesystem::path& dem_h5,
                                            const std::string& label) {
  auto f = core::H5File::Open(dem_h5);
  if (!f) return tl::unexpected(f.error());
  auto obs = f->root().OpenGroup("observables");
  if (!obs) return tl::unexpected(obs.error());
  auto g = obs->OpenGroup("energy_balance_plot_units");
  if (!g) {
    return core::Fail(core::ErrorCode::kData,
                      "{}: no /observables/energy_balance_plot_units (the run has not finished)",
                      dem_h5.string());
  }
  ProfileCurve c;
  c.label = label;
  auto names = g->Children();
  if (!names) return tl::unexpected(names.error());
  for (const std::string& n : *names) {
    auto v = g->ReadColumn(n);
    if (!v) return tl::unexpected(v.error());
    c.columns[n] = std::move(*v);
  }
  if (c.columns.count("z_above_bed") == 0) {
    return core::Fail(core::ErrorCode::kData, "{}: energy_balance_plot_units has no z_above_bed",
                      dem_h5.string());
  }
  return c;
}

core::Status WriteProfileFigures(const std::filesystem::path& dir,
                                 std::span<const ProfileCurve> curves,
                                 const ProfileFigureOptions& o) {
  if (curves.empty()) return core::Fail(core::ErrorCode::kInvalidArgument, "no profile to plot");
  double top = o.z_hi;
  if (!(top > 0)) {
    // Up to where the grains are, at most 10 d (bedload) or 30 d (saltation) above the bed: the
    // balance terms live near and inside the bed (the paper plots from -4 d).
    top = 0;
    for (const ProfileCurve& c : curves) top = std::max(top, AutoTop(c));
    top = std::min(top, o.saltation ? 30.0 : 10.0);
  }
  const std::string zl = "z - z#d0#u (d)";
  const std::string gu = "(#gr#dp#u g~ U)";
  const double full_top = top;
  auto panel = [&](const std::string& title, const std::string& xl,
                   const std::vector<std::pair<std::string, std::string>>& quantities,
                   bool zero_line, double panel_top = 0) {
    const double top = panel_top > 0 ? std::min(panel_top, full_top) : full_top;
    PlotPanel p;
    p.title = title;
    p.x_label = xl;
    p.y_label = zl;
    p.y_range = std::make_pair(o.z_lo, top);
    p.y_zero_lines = {0};
    if (zero_line) p.x_zero_lines = {0};
    for (size_t ci = 0; ci < curves.size(); ++ci) {
      for (size_t qi = 0; qi < quantities.size(); ++qi) {
        const auto& [name, qlabel] = quantities[qi];
        std::string label = curves.size() == 1 ? qlabel
                            : quantities.size() == 1
                                ? curves[ci].label
                                : fmt::format("{}, {}", qlabel, curves[ci].label);
        p.series.push_back(
            Series(curves[ci], name, o.z_lo, top, label,
                   static_cast<int>((curves.size() == 1 ? qi : ci) % core::kPlotPalette.size()),
                   static_cast<int>(qi) + 1));
      }
    }
    return p;
  };
  struct Fig {
    const char* stem;
    const char* title;
    PlotPanel left, right;
  };
  const Fig figs[] = {
      {"fig1_dissipation", "fluctuation-energy dissipation",
       panel("collisional and drag dissipation", "#gG#dii#u " + gu,
             {{"gamma_coll_ii", "#gG#ucoll#d#dii#u"}, {"gamma_drag_ii", "#gG#udrag#d#dii#u"}}, true,
             10.0),
       panel("vertical components", "#gG#dzz#u " + gu,
             {{"gamma_coll_zz", "#gG#ucoll#d#dzz#u"}, {"gamma_drag_zz", "#gG#udrag#d#dzz#u"}}, true,
             10.0)},
      {"fig2_heat_flux", "granular heat flux and temperature",
       panel("heat flux", "q#dzii#u (#gr#dp#u g~ d U)",
             {{"q_zii", "q#dzii#u"}, {"q_c_zii", "q#uc#d#dzii#u"}}, true),
       panel("granular temperature", "T (U#u2#d)", {{"T", "T"}}, false)},
      {"fig3_velocity", "mean velocity and shear",
       panel("normalised velocity", "<v#dx#u>/√T", {{"velocity_x_over_sqrt_T", "<v#dx#u>/√T"}},
             false),
       panel("shear ratio", "R = (d<v#dx#u>/dz)/(√T/d)", {{"shear_ratio_R", "R"}}, true)},
      {"fig4_anisotropy", "anisotropy and gamma(z)",
       panel("temperature anisotropy", "T#dxx#u/T#dzz#u", {{"T_xx_over_T_zz", "T#dxx#u/T#dzz#u"}},
             false),
       panel("#gg(z) and P(>z)/M(>z)", "#gg (g~ U)",
             {{"gamma_z", "#gg(z)"}, {"gamma_e3", "P(>z)/M(>z)"}}, true)},
  };
  for (const Fig& f : figs) {
    core::FigureOptions fo;
    fo.rows = 1;
    fo.cols = 2;
    fo.width_px = 1200;
    fo.height_px = 600;
    fo.title = o.title.empty() ? f.title : fmt::format("{}: {}", o.title, f.title);
    fo.formats = o.formats;
    const PlotPanel panels[] = {f.left, f.right};
    SPLASH_RETURN_IF_ERROR(
        core::WriteFigure(dir / (o.prefix + f.stem), fo, std::span<const PlotPanel>(panels)));
  }
  return core::Ok();
}

}  // namespace splash::sim

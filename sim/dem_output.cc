#include "sim/dem_output.h"

#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/hdf5_file.h"
#include "core/samples.h"
#include "core/version.h"
#include "sim/dem_figures.h"

namespace splash::sim {
namespace {

using core::H5Group;

core::Status WriteTimeSeries(H5Group& parent, const std::string& name,
                             const std::vector<int64_t>& step, const std::vector<double>& time,
                             const std::vector<double>& value, const std::string& unit) {
  auto g = parent.CreateGroup(name);
  if (!g) return tl::unexpected(g.error());
  SPLASH_RETURN_IF_ERROR(g->WriteIntColumn("step", step, ""));
  SPLASH_RETURN_IF_ERROR(g->WriteColumn("time", time, "d/U"));
  return g->WriteColumn("value", value, unit);
}

core::Status WriteSnapshots(H5Group& all, const TransportRun& run) {
  const auto& snaps = run.snapshots();
  const size_t t = snaps.size();
  const size_t n = run.system().particles().size();
  std::vector<int64_t> step;
  std::vector<double> time, pos, vel, omega;
  for (const auto& s : snaps) {
    step.push_back(s.step);
    time.push_back(s.time);
    for (size_t i = 0; i < n; ++i) {
      pos.push_back(s.x[i]);
      pos.push_back(s.z[i]);
      vel.push_back(s.vx[i]);
      vel.push_back(s.vz[i]);
      omega.push_back(s.omega[i]);
    }
  }
  struct Element {
    const char* name;
    const std::vector<double>* data;
    std::vector<size_t> shape;
    const char* unit;
  };
  for (const Element& e :
       {Element{"position", &pos, {t, n, 2}, "d"}, Element{"velocity", &vel, {t, n, 2}, "U"},
        Element{"angular_velocity", &omega, {t, n}, "U/d (clockwise)"}}) {
    auto g = all.CreateGroup(e.name);
    if (!g) return tl::unexpected(g.error());
    SPLASH_RETURN_IF_ERROR(g->WriteIntColumn("step", step, ""));
    SPLASH_RETURN_IF_ERROR(g->WriteColumn("time", time, "d/U"));
    SPLASH_RETURN_IF_ERROR(g->WriteArray("value", *e.data, e.shape, e.unit));
  }
  std::vector<double> diameter;
  std::vector<int64_t> species;
  for (const Particle& p : run.system().particles()) {
    diameter.push_back(p.d);
    species.push_back(p.fixed ? 1 : 0);
  }
  SPLASH_RETURN_IF_ERROR(all.WriteColumn("diameter", diameter, "d"));
  SPLASH_RETURN_IF_ERROR(all.WriteIntColumn("species", species, "0 mobile, 1 glued"));
  return core::Ok();
}

core::Status WriteSummaryGroup(H5Group& root, const TransportSummary& s) {
  auto g = root.CreateGroup("summary");
  if (!g) return tl::unexpected(g.error());
  const std::pair<const char*, double> v[] = {
      {"theta", s.theta},
      {"theta_t", s.theta_t},
      {"bed_surface_z0", s.z0},
      {"bed_solid_fraction", s.phi_b},
      {"Q", s.Q},
      {"Q_se", s.Q_se},
      {"Q_sd", s.Q_sd},
      {"Q_acf_min", s.Q_acf_min},
      {"Q_acf_min_lag", s.Q_acf_min_lag},
      {"M", s.M},
      {"M_se", s.M_se},
      {"M_moving", s.M_moving},
      {"M_moving_se", s.M_moving_se},
      {"N_fly", s.n_fly},
      {"N_fly_expected", s.n_fly_expected},
      {"Q_reference_model_md_7_3", s.Q_reference},
      {"M_reference_model_md_7_3", s.M_reference},
      {"transport_layer_height", s.transport_height},
      {"Q_trend_relative_change", s.Q_trend.change},
      {"Q_trend_slope", s.Q_trend.slope},
      {"Q_trend_slope_se", s.Q_trend.slope_se},
      {"M_trend_relative_change", s.M_trend.change},
      {"M_trend_slope", s.M_trend.slope},
      {"M_trend_slope_se", s.M_trend.slope_se},
      {"stress_closure_max_relative_error", s.closure.max_relative_error},
      {"stress_closure_worst_height", s.closure.at_height},
      {"method_of_planes_T1_max_error", s.t1_max_error},
      {"gamma_13d_mass_weighted", s.gamma_window_mass},
      {"gamma_13d_number_weighted", s.gamma_window_number},
      {"P_coll_above_minus_4d", s.p_coll_above_minus4},
      {"P_coll_whole_range", s.p_coll_all},
      {"E1_residual_over_peak", s.e1_residual},
      {"E2_residual_over_peak", s.e2_residual},
      {"E1_residual_beyond_3se", s.e1_excess},
      {"E2_residual_beyond_3se", s.e2_excess},
      {"E2c_residual_over_peak", s.e2c_residual},
      {"E2c_residual_beyond_3se", s.e2c_excess},
      {"method_of_planes_T2_max_error", s.t2_max_error},
      {"gamma_13d_mass_weighted_se", s.gamma_window_mass_se},
      {"gamma_13d_number_weighted_se", s.gamma_window_number_se},
      {"P_coll_above_minus_4d_se", s.p_coll_above_minus4_se},
      {"P_coll_whole_range_se", s.p_coll_all_se},
      {"Txx_over_Tzz_0_2d_above_bed", s.anisotropy_near_bed},
      {"time", s.time},
      {"dt", s.dt}};
  for (const auto& [k, x] : v) SPLASH_RETURN_IF_ERROR(g->SetAttribute(k, x));
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("steady", static_cast<int64_t>(s.steady)));
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("transport_sustained", static_cast<int64_t>(s.sustained)));
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("particles", static_cast<int64_t>(s.particles)));
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("energy_closed", static_cast<int64_t>(s.energy_closed)));
  SPLASH_RETURN_IF_ERROR(
      g->SetAttribute("health", s.health.empty() ? std::string("all checks passed")
                                                 : fmt::format("{}", fmt::join(s.health, "; "))));
  return g->SetAttribute(
      "units", "Q: rho_p d U; M: rho_p d; heights: d in DEM coordinates (glued row at 0)");
}

// /h5md: the H5MD 1.1 header (version, author, creator).
core::Status WriteH5mdHeader(H5Group& root) {
  auto h5md = root.CreateGroup("h5md");
  if (!h5md) return tl::unexpected(h5md.error());
  SPLASH_RETURN_IF_ERROR(h5md->SetAttribute("version", std::vector<int64_t>{1, 1}));
  auto author = h5md->CreateGroup("author");
  if (!author) return tl::unexpected(author.error());
  SPLASH_RETURN_IF_ERROR(author->SetAttribute("name", "splash user"));
  auto creator = h5md->CreateGroup("creator");
  if (!creator) return tl::unexpected(creator.error());
  SPLASH_RETURN_IF_ERROR(creator->SetAttribute("name", "splash dem run"));
  return creator->SetAttribute("version", core::Version());
}

// /particles/all: the box and the particle snapshots.
core::Status WriteParticles(H5Group& root, const TransportRun& run) {
  const TransportOptions& o = run.options();
  auto particles = root.CreateGroup("particles");
  if (!particles) return tl::unexpected(particles.error());
  auto all = particles->CreateGroup("all");
  if (!all) return tl::unexpected(all.error());
  auto box = all->CreateGroup("box");
  if (!box) return tl::unexpected(box.error());
  SPLASH_RETURN_IF_ERROR(box->SetAttribute("dimension", static_cast<int64_t>(2)));
  SPLASH_RETURN_IF_ERROR(
      box->SetAttribute("boundary", std::vector<std::string>{"periodic", "none"}));
  const std::vector<double> edges = {o.length_x, o.fluid_height};
  SPLASH_RETURN_IF_ERROR(box->WriteColumn("edges", edges, "d"));
  return WriteSnapshots(*all, run);
}

// /observables: the run's time series.
core::Status WriteObservables(H5Group& obs, const TransportRun& run) {
  const auto& s = run.series();
  SPLASH_RETURN_IF_ERROR(WriteTimeSeries(obs, "Q", s.step, s.time, s.Q, "rho_p d U"));
  SPLASH_RETURN_IF_ERROR(WriteTimeSeries(obs, "M", s.step, s.time, s.M, "rho_p d"));
  SPLASH_RETURN_IF_ERROR(WriteTimeSeries(obs, "M_moving", s.step, s.time, s.M_moving, "rho_p d"));
  SPLASH_RETURN_IF_ERROR(
      WriteTimeSeries(obs, "kinetic_energy", s.step, s.time, s.kinetic_energy, "rho_p d U^2"));
  SPLASH_RETURN_IF_ERROR(
      WriteTimeSeries(obs, "fluid_stress_bed", s.step, s.time, s.tau_f_bed, "rho_p U^2"));
  return WriteTimeSeries(obs, "bed_height", s.step, s.time, s.bed_height, "d");
}

// /fluid: the instantaneous fluid profile.
core::Status WriteFluid(H5Group& root, const TransportRun& run) {
  auto fluid = root.CreateGroup("fluid");
  if (!fluid) return tl::unexpected(fluid.error());
  SPLASH_RETURN_IF_ERROR(fluid->WriteColumn("z", run.fluid().z(), "d"));
  SPLASH_RETURN_IF_ERROR(fluid->WriteColumn("u", run.fluid().u(), "U"));
  SPLASH_RETURN_IF_ERROR(fluid->WriteColumn("mixing_length", run.fluid().mixing_length(), "d"));
  return fluid->WriteColumn("tau_f", run.fluid().tau_f(), "rho_p U^2");
}

// /profiles: the averaged profiles and, once the planes have data, the method-of-planes stresses.
core::Status WriteProfiles(H5Group& root, const TransportRun& run) {
  auto prof = root.CreateGroup("profiles");
  if (!prof) return tl::unexpected(prof.error());
  const auto p = run.AveragedProfiles();
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("z", p.z, "d"));
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("density", p.density, "rho_p"));
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("velocity_x", p.velocity_x, "U"));
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("fluid_cell_z", p.fluid_z, "d"));
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("solid_fraction", p.solid_fraction, "1"));
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("fluid_node_z", p.fluid_node_z, "d"));
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("fluid_u", p.fluid_u, "U"));
  const PlaneStress& pl = run.planes();
  if (pl.steps() == 0) return core::Ok();
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("plane_z", pl.heights(), "d"));
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("P_zx", pl.P(0), "rho_p U^2"));
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("P_zz", pl.P(1), "rho_p U^2"));
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("P_zx_contact", pl.contact(0), "rho_p U^2"));
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("P_zx_kinetic", pl.kinetic(0), "rho_p U^2"));
  SPLASH_RETURN_IF_ERROR(prof->WriteColumn("external_force_above_x", pl.external(0), "rho_p U^2"));
  return prof->WriteColumn("tau_f_planes", pl.tau_f(), "rho_p U^2");
}

// /observables/energy_balance_plot_units: the energy-balance profiles in the plot units of
// model.md 6.6, heights above the bed surface z0 of the summary.
core::Status WriteEnergyPlotUnits(H5Group& obs, const TransportRun& run,
                                  const TransportSummary& summary) {
  auto pg = obs.CreateGroup("energy_balance_plot_units");
  if (!pg) return tl::unexpected(pg.error());
  const ProfileCurve c = RunProfileCurve(run, summary, "");
  SPLASH_RETURN_IF_ERROR(pg->WriteColumn("z_above_bed", c.columns.at("z_above_bed"), "d"));
  for (const ProfileColumn& col : ProfileColumns()) {
    SPLASH_RETURN_IF_ERROR(pg->WriteColumn(col.name, c.columns.at(col.name), col.plot_unit));
    const std::string se_name = std::string(col.name) + "_se";
    SPLASH_RETURN_IF_ERROR(pg->WriteColumn(se_name, c.columns.at(se_name), col.plot_unit));
  }
  return pg->SetAttribute("units",
                          "g~ = (s-1) g / s; U = sqrt((s-1) g d); value = code value * s^k");
}

// /observables/energy_balance: the fluctuation-energy balance profiles (model.md 6; code units,
// DEM coordinates) with their block standard errors; with a summary, also in plot units.
core::Status WriteEnergyBalance(H5Group& obs, const TransportRun& run,
                                const std::optional<TransportSummary>& summary) {
  const TransportOptions& o = run.options();
  auto eg = obs.CreateGroup("energy_balance");
  if (!eg) return tl::unexpected(eg.error());
  const auto e = run.energy().Compute(1.0 / o.s, run.exclusion_top());
  std::vector<EnergyBalance::Profiles> blocks;
  for (const EnergyBalance& b : run.EnergyBlocks()) {
    blocks.push_back(b.Compute(1.0 / o.s, run.exclusion_top()));
  }
  const EnergyBalance::Profiles se = BlockStandardErrors(blocks);
  SPLASH_RETURN_IF_ERROR(eg->WriteColumn("z", e.z, "d"));
  for (const ProfileColumn& c : ProfileColumns()) {
    SPLASH_RETURN_IF_ERROR(eg->WriteColumn(c.name, e.*c.member, c.unit));
    if (!blocks.empty()) {
      SPLASH_RETURN_IF_ERROR(eg->WriteColumn(std::string(c.name) + "_se", se.*c.member, c.unit));
    }
  }
  SPLASH_RETURN_IF_ERROR(eg->SetAttribute("error_blocks", static_cast<int64_t>(blocks.size())));
  SPLASH_RETURN_IF_ERROR(eg->SetAttribute(
      "se", "<name>_se: standard error from the spread of the block profiles (sd/sqrt(n))"));
  if (summary) SPLASH_RETURN_IF_ERROR(WriteEnergyPlotUnits(obs, run, *summary));
  SPLASH_RETURN_IF_ERROR(eg->SetAttribute("e1_residual_over_peak", e.e1_residual));
  return eg->SetAttribute("e2_residual_over_peak", e.e2_residual);
}

// /parameters: the resolved configuration and where the run stands; then the provenance.
core::Status WriteParameters(H5Group& root, const TransportRun& run,
                             const core::Provenance& provenance) {
  auto params = root.CreateGroup("parameters");
  if (!params) return tl::unexpected(params.error());
  SPLASH_RETURN_IF_ERROR(params->SetAttribute("resolved_config", provenance.config_toml));
  SPLASH_RETURN_IF_ERROR(params->SetAttribute("progress_step", static_cast<int64_t>(run.step())));
  SPLASH_RETURN_IF_ERROR(
      params->SetAttribute("total_steps", static_cast<int64_t>(run.total_steps())));
  SPLASH_RETURN_IF_ERROR(params->SetAttribute("phase", run.phase()));
  SPLASH_RETURN_IF_ERROR(params->SetAttribute("dt", run.system().dt()));
  return core::WriteProvenance(root, provenance);
}

}  // namespace

core::Status WriteH5md(const std::filesystem::path& path, const TransportRun& run,
                       const std::optional<TransportSummary>& summary,
                       const core::Provenance& provenance) {
  return core::WriteAtomically(path, [&](const std::filesystem::path& tmp) -> core::Status {
    auto f = core::H5File::Create(tmp);
    if (!f) return tl::unexpected(f.error());
    H5Group& root = f->root();
    SPLASH_RETURN_IF_ERROR(WriteH5mdHeader(root));
    SPLASH_RETURN_IF_ERROR(WriteParticles(root, run));
    auto obs = root.CreateGroup("observables");
    if (!obs) return tl::unexpected(obs.error());
    SPLASH_RETURN_IF_ERROR(WriteObservables(*obs, run));
    SPLASH_RETURN_IF_ERROR(WriteFluid(root, run));
    SPLASH_RETURN_IF_ERROR(WriteProfiles(root, run));
    if (run.energy().kinetic_samples() > 0 && run.energy().contact_steps() > 0) {
      SPLASH_RETURN_IF_ERROR(WriteEnergyBalance(*obs, run, summary));
    }
    if (summary) SPLASH_RETURN_IF_ERROR(WriteSummaryGroup(root, *summary));
    SPLASH_RETURN_IF_ERROR(WriteParameters(root, run, provenance));
    return f->Close();
  });
}

core::Status WriteParaView(const std::filesystem::path& dir, const TransportRun& run) {
  std::error_code ec;
  std::filesystem::create_directories(dir / "snapshots", ec);
  if (ec) {
    return core::Fail(core::ErrorCode::kIo, "{}: cannot create directory: {}",
                      (dir / "snapshots").string(), ec.message());
  }
  const auto& ps = run.system().particles();
  std::string pvd =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (const auto& s : run.snapshots()) {
    const std::string name = fmt::format("snapshots/step_{:010d}.vtp", s.step);
    std::string x = fmt::format(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
        "byte_order=\"LittleEndian\">\n<PolyData>\n<Piece NumberOfPoints=\"{}\" "
        "NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
        "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
        s.x.size());
    for (size_t i = 0; i < s.x.size(); ++i) x += fmt::format("{} 0 {}\n", s.x[i], s.z[i]);
    x += "</DataArray>\n</Points>\n<PointData Scalars=\"diameter\" Vectors=\"velocity\">\n";
    x += "<DataArray type=\"Float64\" Name=\"diameter\" format=\"ascii\">\n";
    for (const Particle& p : ps) x += fmt::format("{}\n", p.d);
    x += "</DataArray>\n<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" "
         "format=\"ascii\">\n";
    for (size_t i = 0; i < s.x.size(); ++i) x += fmt::format("{} 0 {}\n", s.vx[i], s.vz[i]);
    x += "</DataArray>\n<DataArray type=\"Float64\" Name=\"omega\" format=\"ascii\">\n";
    for (double w : s.omega) x += fmt::format("{}\n", w);
    x += "</DataArray>\n<DataArray type=\"Int32\" Name=\"glued\" format=\"ascii\">\n";
    for (const Particle& p : ps) x += p.fixed ? "1\n" : "0\n";
    x += "</DataArray>\n</PointData>\n</Piece>\n</PolyData>\n</VTKFile>\n";
    SPLASH_RETURN_IF_ERROR(core::WriteTextAtomically(dir / name, x));
    pvd +=
        fmt::format("<DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>\n", s.time, name);
  }
  pvd += "</Collection>\n</VTKFile>\n";
  return core::WriteTextAtomically(dir / "dem.pvd", pvd);
}

core::Status WriteSummaryJson(const std::filesystem::path& path, const TransportSummary& s,
                              const core::Provenance& provenance) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json j = {
      {"theta", s.theta},
      {"theta_t", s.theta_t},
      {"theta_over_theta_t", s.theta_t > 0 ? num(s.theta / s.theta_t) : nlohmann::json()},
      {"s", s.s},
      {"Re", s.Re},
      {"particles", s.particles},
      {"steps", s.steps},
      {"time", s.time},
      {"bed_surface_z0", s.z0},
      {"bed_solid_fraction", s.phi_b}};
  j["Q"] = {{"value", s.Q},
            {"se", s.Q_se},
            {"sd", s.Q_sd},
            {"autocorrelation_min", num(s.Q_acf_min)},
            {"autocorrelation_min_lag", num(s.Q_acf_min_lag)},
            {"reference_model_md_7_3", s.Q_reference},
            {"unit", "rho_p d U"}};
  j["M"] = {{"value", s.M},
            {"se", s.M_se},
            {"reference_model_md_7_3", s.M_reference},
            {"unit", "rho_p d"}};
  j["M_moving"] = {{"value", s.M_moving},
                   {"se", s.M_moving_se},
                   {"reference_model_md_7_3", s.M_reference},
                   {"unit", "rho_p d"}};
  j["N_fly"] = s.n_fly;
  j["N_fly_expected"] = s.n_fly_expected;
  j["transport_layer_height"] = num(s.transport_height);
  j["transport_sustained"] = s.sustained;
  j["steady_state"] = {{"steady", s.steady},
                       {"Q_trend_no_trend", s.Q_trend.no_trend},
                       {"Q_trend_relative_change", num(s.Q_trend.change)},
                       {"M_trend_no_trend", s.M_trend.no_trend},
                       {"M_trend_relative_change", num(s.M_trend.change)},
                       {"stress_closure_max_relative_error", s.closure.max_relative_error},
                       {"stress_closure_worst_height", s.closure.at_height},
                       {"stress_closure_within_2_percent", s.closure.closed},
                       {"method_of_planes_T1_max_error", s.t1_max_error}};
  j["energy_balance"] = {{"gamma_13d_mass_weighted", num(s.gamma_window_mass)},
                         {"gamma_13d_number_weighted", num(s.gamma_window_number)},
                         {"gamma_unit", "U^3/d (code units; divide by g~ = 1/s for g~ U)"},
                         {"P_coll_above_minus_4d", num(s.p_coll_above_minus4)},
                         {"P_coll_whole_range", num(s.p_coll_all)},
                         {"E1_residual_over_peak", num(s.e1_residual)},
                         {"E2_residual_over_peak", num(s.e2_residual)},
                         {"E1_residual_beyond_3se", num(s.e1_excess)},
                         {"E2_residual_beyond_3se", num(s.e2_excess)},
                         {"E2c_residual_over_peak", num(s.e2c_residual)},
                         {"E2c_residual_beyond_3se", num(s.e2c_excess)},
                         {"closed_within_5_percent", s.energy_closed},
                         {"gamma_13d_mass_weighted_se", num(s.gamma_window_mass_se)},
                         {"gamma_13d_number_weighted_se", num(s.gamma_window_number_se)},
                         {"P_coll_above_minus_4d_se", num(s.p_coll_above_minus4_se)},
                         {"P_coll_whole_range_se", num(s.p_coll_all_se)},
                         {"error_blocks", s.energy_blocks},
                         {"Txx_over_Tzz_0_2d_above_bed", num(s.anisotropy_near_bed)},
                         {"pairing",
                          "default: Gamma^coll[v] with the total-stress W^shear and "
                          "the field-point q^c; E2c: Gamma^coll[c], W^shear,t, centre q^c"}};
  j["health"] = s.health;
  j["steady_state"]["method_of_planes_T2_max_error"] = s.t2_max_error;
  j["provenance"] = nlohmann::json::parse(provenance.ToJson());
  return core::WriteTextAtomically(path, j.dump(2) + "\n");
}

core::Status WriteDemSamples(const std::filesystem::path& path, const TransportRun& run, double z0,
                             const core::Provenance& provenance) {
  const auto& s = run.samples();
  core::SamplesFile f;
  f.calibration.unit_system = "dimensionless";
  f.calibration.d = 1;
  f.calibration.rho_p = 1;
  f.calibration.rho_f = 1.0 / run.options().s;
  f.calibration.g = 1.0 / (run.options().s - 1);
  f.calibration.frame_rate = 1.0 / (run.sample_every() * run.system().dt());
  std::vector<double> z(s.z.size());
  for (size_t k = 0; k < z.size(); ++k) z[k] = s.z[k] - z0;
  f.table.AddColumn("particle", "1", s.particle, true);
  f.table.AddColumn("frame", "frame", s.frame, true);
  f.table.AddColumn("t", "d/U", s.t);
  f.table.AddColumn("x", "d", s.x);
  f.table.AddColumn("z", "d", z);
  f.table.AddColumn("vx", "U", s.vx);
  f.table.AddColumn("vz", "U", s.vz);
  f.table.AddColumn("mass", "rho_p d^3", s.mass);
  return core::WriteSamplesHdf5(path, f, provenance);
}

std::string FormatSummary(const TransportSummary& s) {
  return fmt::format(
      "Theta = {:.4g} (Theta/Theta_t = {:.3g}), {} grains, t = {:.4g} d/U\n"
      "bed surface z0 = {:.3f} d (phi_b = {:.3f}); transport layer height {:.3g} d\n"
      "transport {}\n"
      "Q = {:.4g} +- {:.2g} rho_p d U   (model.md 7.3: {:.3g}; ratio {:.2f})\n"
      "M = {:.4g} +- {:.2g} rho_p d     (centres above z0, static top layer included)\n"
      "M_moving = {:.4g} +- {:.2g} rho_p d (> 0.05 U; (Theta - Theta_t)/0.63 = {:.3g}; ratio "
      "{:.2f}); N_fly = {:.3g} grains in flight\n"
      "steady state: {} (trend over the second half: Q {:+.1f} % [{}], M {:+.1f} % [{}]; "
      "tau_f + tau_p = tau within {:.2f} % above z0 + 1 d (worst at z = {:.1f} d) [{}]; "
      "method of planes T1 max error {:.2f} % of tau)\n"
      "energy balance: gamma(13d +- 5d) = {:.3g} +- {:.2g} (mass) / {:.3g} +- {:.2g} (number) "
      "U^3/d; P^coll = {:.3f} +- {:.3f} (whole column), {:.3f} +- {:.3f} (z - z0 >= -4 d); "
      "closures E1 "
      "{:.1f} %, E2 {:.1f} %, E2[c] {:.1f} % of the peak flux ({:.1f} %, {:.1f} %, {:.1f} % beyond "
      "3 se; {} error blocks); T2 {:.2f} %\n"
      "health: {}\n",
      s.theta, s.theta_t > 0 ? s.theta / s.theta_t : NAN, s.particles, s.time, s.z0, s.phi_b,
      s.transport_height,
      s.sustained ? "sustained"
                  : "NOT sustained (died out or never started: Q below 5 % of the reference and "
                    "not 5 se above 0 and steady)",
      s.Q, s.Q_se, s.Q_reference, s.Q / s.Q_reference, s.M, s.M_se, s.M_moving, s.M_moving_se,
      s.M_reference, s.M_moving / s.M_reference, s.n_fly, s.steady ? "yes" : "NO",
      100 * s.Q_trend.change, s.Q_trend.no_trend ? "no trend" : "TREND", 100 * s.M_trend.change,
      s.M_trend.no_trend ? "no trend" : "TREND", 100 * s.closure.max_relative_error,
      s.closure.at_height, s.closure.closed ? "ok" : "NOT closed", 100 * s.t1_max_error,
      s.gamma_window_mass, s.gamma_window_mass_se, s.gamma_window_number, s.gamma_window_number_se,
      s.p_coll_all, s.p_coll_all_se, s.p_coll_above_minus4, s.p_coll_above_minus4_se,
      100 * s.e1_residual, 100 * s.e2_residual, 100 * s.e2c_residual, 100 * s.e1_excess,
      100 * s.e2_excess, 100 * s.e2c_excess, s.energy_blocks, 100 * s.t2_max_error,
      s.health.empty() ? std::string("all checks passed")
                       : fmt::format("FLAGGED: {}", fmt::join(s.health, "; ")));
}

}  // namespace splash::sim

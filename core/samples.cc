#include "core/samples.h"

#include <cmath>

#include "core/atomic_file.h"
#include "core/hdf5_file.h"

namespace splash::core {

double Calibration::velocity_scale() const { return std::sqrt((s() - 1) * g * d); }

Status Calibration::Validate() const {
  if (unit_system != "SI" && unit_system != "dimensionless") {
    return Fail(ErrorCode::kInvalidArgument,
                "calibration.unit_system must be \"SI\" or \"dimensionless\", got \"{}\"",
                unit_system);
  }
  if (!(d > 0) || !std::isfinite(d)) {
    return Fail(ErrorCode::kInvalidArgument, "calibration.d must be > 0, got {}", d);
  }
  if (!(rho_f > 0)) {
    return Fail(ErrorCode::kInvalidArgument, "calibration.rho_f must be > 0, got {}", rho_f);
  }
  if (!(rho_p > rho_f)) {
    return Fail(ErrorCode::kInvalidArgument,
                "calibration.rho_p must exceed rho_f (s > 1), got rho_p = {}, rho_f = {}", rho_p,
                rho_f);
  }
  if (!(g > 0) || !std::isfinite(g)) {
    return Fail(ErrorCode::kInvalidArgument, "calibration.g must be > 0, got {}", g);
  }
  if (frame_rate < 0) {
    return Fail(ErrorCode::kInvalidArgument, "calibration.frame_rate must be >= 0, got {}",
                frame_rate);
  }
  return Ok();
}

const std::vector<std::string>& RequiredSampleColumns() {
  static const std::vector<std::string> cols = {"particle", "frame", "t", "x", "z", "vx", "vz"};
  return cols;
}

std::string SampleColumnUnit(const std::string& name, const Calibration& cal) {
  if (name == "particle" || name == "flags" || name == "z_over_d") return "1";
  if (name == "frame") return "frame";
  if (name == "t") return cal.time_unit();
  if (name == "x" || name == "z") return cal.length_unit();
  if (name == "mass") return cal.mass_unit();
  if (name == "vx" || name == "vz" || name == "sigma_vx" || name == "sigma_vz") {
    return cal.velocity_unit();
  }
  if (name == "flux") return "counts";
  return "";
}

std::vector<ExtendibleTable::ColumnSpec> SampleColumnSpecs(const std::vector<std::string>& names,
                                                           const Calibration& cal) {
  std::vector<ExtendibleTable::ColumnSpec> specs;
  for (const std::string& n : names) {
    specs.push_back({n, SampleColumnUnit(n, cal), n == "particle" || n == "frame" || n == "flags"});
  }
  return specs;
}

Status ValidateSamples(const Table& table, const Calibration& cal, const std::string& source) {
  SPLASH_RETURN_IF_ERROR(
      cal.Validate().map_error([&](const Error& e) { return e.WithContext(source); }));
  SPLASH_RETURN_IF_ERROR(
      table.Validate().map_error([&](const Error& e) { return e.WithContext(source); }));
  auto expected_unit = [&](const std::string& name) { return SampleColumnUnit(name, cal); };
  std::vector<std::string> check = RequiredSampleColumns();
  for (const char* opt : {"sigma_vx", "sigma_vz", "mass"}) {
    if (table.Has(opt)) check.push_back(opt);
  }
  for (const std::string& name : check) {
    auto c = table.Require(name, source);
    if (!c) return tl::unexpected(c.error());
    if ((*c)->unit.empty()) {
      return Fail(ErrorCode::kData, "{}: column '{}' has no unit", source, name);
    }
    if ((*c)->unit != expected_unit(name)) {
      return Fail(ErrorCode::kData, "{}: column '{}' has unit '{}', expected '{}' ({} units)",
                  source, name, (*c)->unit, expected_unit(name), cal.unit_system);
    }
  }
  // Identifiers: a fractional or negative frame would stretch a track and break time blocks.
  for (const char* name : {"particle", "frame"}) {
    const std::vector<double>& v = table.Get(name).values;
    for (size_t i = 0; i < v.size(); ++i) {
      if (!(std::isfinite(v[i]) && v[i] >= 0 && v[i] == std::floor(v[i]) && v[i] < 9.007e15)) {
        return Fail(
            ErrorCode::kData,
            "{}: data row {} (counting from 1): column '{}' must be a non-negative integer, "
            "got {}",
            source, i + 1, name, v[i]);
      }
    }
  }
  return Ok();
}

Status WriteCalibrationGroup(H5Group& root, const Calibration& c) {
  auto cal = root.CreateGroup("calibration");
  if (!cal) return tl::unexpected(cal.error());
  const bool si = c.unit_system == "SI";
  SPLASH_RETURN_IF_ERROR(cal->SetAttribute("unit_system", c.unit_system));
  SPLASH_RETURN_IF_ERROR(cal->WriteScalar("d", c.d, c.length_unit()));
  SPLASH_RETURN_IF_ERROR(cal->WriteScalar("rho_p", c.rho_p, si ? "kg/m^3" : "rho_p"));
  SPLASH_RETURN_IF_ERROR(cal->WriteScalar("rho_f", c.rho_f, si ? "kg/m^3" : "rho_p"));
  SPLASH_RETURN_IF_ERROR(cal->WriteScalar("g", c.g, si ? "m/s^2" : "U^2/d"));
  return cal->WriteScalar("frame_rate", c.frame_rate, si ? "1/s" : "U/d");
}

Result<const Column*> RequireFlux(const Table& table, const std::string& needed_by) {
  const Column* flux = table.Find("flux");
  if (!flux) {
    return Fail(ErrorCode::kData,
                "the samples have no 'flux' column: {} needs each grain's brightness (samples of "
                "splash track since 2026-12-21)",
                needed_by);
  }
  return flux;
}

Result<FluxSamples> ReadFluxSamples(const SamplesFile& samples, const std::string& needed_by) {
  const Table& t = samples.table;
  auto flux = RequireFlux(t, needed_by);
  if (!flux) return tl::unexpected(flux.error());
  return FluxSamples{t.Get("z").values, t.Get("vx").values, t.Get("vz").values, *flux,
                     samples.calibration.d};
}

Status WriteSamplesHdf5(const std::filesystem::path& path, const SamplesFile& samples,
                        const Provenance& provenance) {
  SPLASH_RETURN_IF_ERROR(ValidateSamples(samples.table, samples.calibration, path.string()));
  return WriteAtomically(path, [&](const std::filesystem::path& tmp) -> Status {
    auto f = H5File::Create(tmp);
    if (!f) return tl::unexpected(f.error());
    H5Group& root = f->root();
    SPLASH_RETURN_IF_ERROR(root.SetAttribute("splash_format", "samples"));
    SPLASH_RETURN_IF_ERROR(root.SetAttribute("splash_format_version", int64_t{1}));
    SPLASH_RETURN_IF_ERROR(root.WriteTable("samples", samples.table));
    SPLASH_RETURN_IF_ERROR(WriteCalibrationGroup(root, samples.calibration));
    SPLASH_RETURN_IF_ERROR(WriteProvenance(root, provenance));
    return f->Close();
  });
}

namespace {
std::string CalibrationLine(const Calibration& c) {
  return fmt::format("calibration: unit_system={},d={},rho_p={},rho_f={},g={},frame_rate={}",
                     c.unit_system, c.d, c.rho_p, c.rho_f, c.g, c.frame_rate);
}
}  // namespace

Status WriteSamplesCsv(const std::filesystem::path& path, const SamplesFile& samples,
                       const Provenance& provenance) {
  SPLASH_RETURN_IF_ERROR(ValidateSamples(samples.table, samples.calibration, path.string()));
  std::vector<std::string> comments = {"splash samples table (docs/formats/samples.md)",
                                       CalibrationLine(samples.calibration)};
  for (const std::string& c : provenance.ToCsvComments()) comments.push_back(c);
  return WriteCsv(samples.table, path, comments);
}

namespace {

Result<SamplesFile> ReadSamplesCsv(const std::filesystem::path& path) {
  std::vector<std::string> comments;
  auto table = ReadCsv(path, &comments);
  if (!table) return tl::unexpected(table.error());
  SamplesFile out;
  out.table = std::move(*table);
  bool have_cal = false;
  for (const std::string& line : comments) {
    if (line.rfind("calibration:", 0) != 0) continue;
    have_cal = true;
    std::string body = line.substr(12);
    size_t pos = 0;
    while (pos <= body.size()) {
      size_t end = body.find(',', pos);
      if (end == std::string::npos) end = body.size();
      std::string kv = body.substr(pos, end - pos);
      pos = end + 1;
      size_t eq = kv.find('=');
      if (eq == std::string::npos) continue;
      std::string k = kv.substr(kv.find_first_not_of(' '), eq - kv.find_first_not_of(' '));
      std::string v = kv.substr(eq + 1);
      Calibration& c = out.calibration;
      try {
        if (k == "unit_system")
          c.unit_system = v;
        else if (k == "d")
          c.d = std::stod(v);
        else if (k == "rho_p")
          c.rho_p = std::stod(v);
        else if (k == "rho_f")
          c.rho_f = std::stod(v);
        else if (k == "g")
          c.g = std::stod(v);
        else if (k == "frame_rate")
          c.frame_rate = std::stod(v);
      } catch (const std::exception&) {
        return Fail(ErrorCode::kData, "{}: calibration field '{}' has bad value '{}'",
                    path.string(), k, v);
      }
    }
  }
  if (!have_cal) {
    return Fail(ErrorCode::kData, "{}: no '# calibration:' line (d, rho_p, rho_f, g needed)",
                path.string());
  }
  SPLASH_RETURN_IF_ERROR(ValidateSamples(out.table, out.calibration, path.string()));
  return out;
}

Result<SamplesFile> ReadSamplesHdf5(const std::filesystem::path& path) {
  auto f = H5File::Open(path);
  if (!f) return tl::unexpected(f.error());
  const H5Group& root = f->root();
  SamplesFile out;
  if (auto units = root.GetStringAttribute("units"); units && *units == "pixel") {
    return Fail(ErrorCode::kData,
                "{}: tracked in pixel mode (no calibration), so it holds no samples; run splash "
                "track with --calib CALIBRATION.toml",
                path.string());
  }
  auto table = root.ReadTable("samples");
  if (!table) return tl::unexpected(table.error());
  out.table = std::move(*table);
  if (!root.Has("calibration")) {
    return Fail(ErrorCode::kData, "{}: missing /calibration group (d, rho_p, rho_f, g needed)",
                path.string());
  }
  auto cal = root.OpenGroup("calibration");
  if (!cal) return tl::unexpected(cal.error());
  auto us = cal->GetStringAttribute("unit_system");
  if (!us) return tl::unexpected(us.error());
  out.calibration.unit_system = *us;
  for (auto [name, dst] :
       {std::pair{"d", &out.calibration.d}, std::pair{"rho_p", &out.calibration.rho_p},
        std::pair{"rho_f", &out.calibration.rho_f}, std::pair{"g", &out.calibration.g}}) {
    auto v = cal->ReadScalar(name);
    if (!v) return tl::unexpected(v.error());
    *dst = *v;
  }
  if (cal->Has("frame_rate")) {
    auto v = cal->ReadScalar("frame_rate");
    if (!v) return tl::unexpected(v.error());
    out.calibration.frame_rate = *v;
  }
  SPLASH_RETURN_IF_ERROR(ValidateSamples(out.table, out.calibration, path.string()));
  return out;
}

}  // namespace

Result<SamplesFile> ReadSamples(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  if (ext == ".csv") return ReadSamplesCsv(path);
  if (ext == ".h5" || ext == ".hdf5") return ReadSamplesHdf5(path);
  return Fail(ErrorCode::kInvalidArgument, "{}: unknown samples format '{}' (use .h5 or .csv)",
              path.string(), ext);
}

}  // namespace splash::core

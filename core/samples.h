// The samples table: the contract between the experiment side (tracking/), the simulation side
// (sim/) and the statistics (compare/). One row per grain per frame.
//
// Columns (docs/formats/samples.md):
//   particle  track / grain id (integer, unit "1")
//   frame     frame or output index (integer, unit "frame")
//   t         time                    [time unit]
//   x         streamwise position     [length unit]
//   z         height above the bed surface (z = 0 at the bed) [length unit]
//   vx, vz    velocity components     [length unit / time unit]
// Optional: sigma_vx, sigma_vz (velocity uncertainty, same unit as vz), mass [mass unit], flux
// [counts] (the grain's brightness; RequireFlux).
//
// Units: either SI (length "m", time "s", velocity "m/s", mass "kg") or the DEM's dimensionless
// units (length "d", time "d/U", velocity "U", mass "rho_p d^3", with U = sqrt((s-1) g d)).
// The Calibration (grain diameter d, densities, gravity) is stored beside the table in the same
// unit system and is required: without it z/d and g~ are undefined.
// Value types, thread-compatible.
#pragma once

#include <filesystem>
#include <string>

#include "core/error.h"
#include "core/hdf5_file.h"
#include "core/provenance.h"
#include "core/table.h"

namespace splash::core {

struct Calibration {
  std::string unit_system = "SI";  // "SI" or "dimensionless"
  double d = 0;                    // mean grain diameter [m | d]
  double rho_p = 2650;             // particle density [kg/m^3 | rho_p]
  double rho_f = 1.2;              // fluid density [kg/m^3 | rho_p]
  double g = 9.81;                 // gravity [m/s^2 | U^2/d]
  double frame_rate = 0;           // frames per time unit (0: unknown)

  double s() const { return rho_p / rho_f; }
  // Buoyancy-reduced gravity g~ = (s-1) g / s.
  double g_reduced() const { return (s() - 1) * g / s(); }
  // Velocity scale sqrt((s-1) g d).
  double velocity_scale() const;
  std::string length_unit() const { return unit_system == "SI" ? "m" : "d"; }
  std::string velocity_unit() const { return unit_system == "SI" ? "m/s" : "U"; }
  std::string time_unit() const { return unit_system == "SI" ? "s" : "d/U"; }
  std::string mass_unit() const { return unit_system == "SI" ? "kg" : "rho_p d^3"; }
  // Unit of gamma = g~ v^3 / v^2: m^2/s^3 in SI, U^3/d in the DEM's units.
  std::string gamma_unit() const { return unit_system == "SI" ? "m^2/s^3" : "U^3/d"; }
  // kInvalidArgument naming the field: d <= 0, rho_p <= rho_f, g <= 0, unknown unit system.
  Status Validate() const;
};

struct SamplesFile {
  Table table;
  Calibration calibration;
};

// The optional `flux` column (counts: each grain's brightness, the covariate of the selection
// correction; samples of `splash track` since 2026-12-21). kData naming `needed_by` when absent.
Result<const Column*> RequireFlux(const Table& table, const std::string& needed_by);

// What a flux-weighted computation reads from a samples file: z, vx, vz (the file's units), the
// flux and the grain diameter d. References into `samples`, which must outlive them; kData naming
// `needed_by` without a flux column (RequireFlux).
struct FluxSamples {
  const std::vector<double>& z;
  const std::vector<double>& vx;
  const std::vector<double>& vz;
  const Column* flux;
  double d;
};
Result<FluxSamples> ReadFluxSamples(const SamplesFile& samples, const std::string& needed_by);

// Names of the required columns, in file order.
const std::vector<std::string>& RequiredSampleColumns();

// The unit a samples column must carry in `cal`'s unit system ("1" for particle, flags and
// z_over_d, "frame", the time, length, mass and velocity units, "counts" for flux); "" for a
// column the format does not know.
std::string SampleColumnUnit(const std::string& name, const Calibration& cal);

// Specs of samples columns for an extendible table (names in the order given; each unit from
// SampleColumnUnit, "" for a name the format does not know; particle, frame and flags integer):
// the one place a writer of samples tables takes them from.
std::vector<ExtendibleTable::ColumnSpec> SampleColumnSpecs(const std::vector<std::string>& names,
                                                           const Calibration& cal);

// Checks required columns, their units against the calibration, and column lengths.
// Errors name `source` and the column.
Status ValidateSamples(const Table& table, const Calibration& cal, const std::string& source);

// Writes the /calibration group (scalar datasets with units, attribute unit_system) into `root`:
// for files that hold a samples table among other tables (`splash track` output).
Status WriteCalibrationGroup(H5Group& root, const Calibration& c);

// HDF5 layout: /samples (table), /calibration (scalar datasets with units, attribute
// unit_system), /provenance. Written atomically.
Status WriteSamplesHdf5(const std::filesystem::path& path, const SamplesFile& samples,
                        const Provenance& provenance);
// CSV: provenance and calibration as '#' lines ("# calibration: d=...,rho_p=...").
Status WriteSamplesCsv(const std::filesystem::path& path, const SamplesFile& samples,
                       const Provenance& provenance);

// Reads .h5/.hdf5 or .csv by extension. A file without calibration or column units is rejected
// with an error naming the file and what is missing.
Result<SamplesFile> ReadSamples(const std::filesystem::path& path);

}  // namespace splash::core

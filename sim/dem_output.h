// Output of a transport run (docs/formats/dem.md):
//  * `dem.h5`, an H5MD 1.1 file: particle snapshots (/particles/all/{position, velocity,
//    angular_velocity} with step/time/value, box with periodic x), /observables (Q, M,
//    kinetic_energy, fluid_stress_bed, bed_height), the instantaneous fluid profile (/fluid), the
//    time-averaged profiles and method-of-planes stresses (/profiles), the bed surface and the
//    steady-state tests (/summary), the resolved parameters and provenance (/parameters);
//  * ParaView: `snapshots/step_<n>.vtp` (points with diameter, velocity, omega, glued flag) and
//    `dem.pvd` listing them with their times;
//  * `summary.json`: the summary figures, for scripts.
// All in the DEM's code units (model.md 1.4; every dataset has a `unit` attribute). Every file is
// written atomically, so a run killed while writing leaves the previous complete file.
#pragma once

#include <filesystem>
#include <optional>

#include "core/error.h"
#include "core/provenance.h"
#include "sim/transport_run.h"

namespace splash::sim {

core::Status WriteH5md(const std::filesystem::path& path, const TransportRun& run,
                       const std::optional<TransportSummary>& summary,
                       const core::Provenance& provenance);

core::Status WriteParaView(const std::filesystem::path& dir, const TransportRun& run);

core::Status WriteSummaryJson(const std::filesystem::path& path, const TransportSummary& s,
                              const core::Provenance& provenance);

// The particle samples around the gamma window as a samples file (docs/formats/samples.md) in
// the DEM's dimensionless units: z above the bed surface z0; grains sampled 6-20 d above the
// instantaneous bed (margins around 8-18 d); calibration d = 1, rho_p = 1,
// rho_f = 1/s, g = 1/(s-1), frame rate = 1/(sample_every dt). `splash gamma` reads it.
core::Status WriteDemSamples(const std::filesystem::path& path, const TransportRun& run, double z0,
                             const core::Provenance& provenance);

// Human-readable summary lines (the result with its steadiness and closure figures).
std::string FormatSummary(const TransportSummary& s);

}  // namespace splash::sim

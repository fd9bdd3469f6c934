// Helpers for compare/ tests: hand-built samples tables in dimensionless units.
#pragma once

#include <vector>

#include "core/samples.h"

namespace splash::compare::testing {

struct Row {
  int particle;
  int frame;
  double z;   // d
  double vz;  // U
  double mass = 1.0;
};

// s = 2, g = 1 (so g~ = 1/2), d = 1.
inline core::SamplesFile MakeSamples(const std::vector<Row>& rows, bool with_mass = false) {
  core::SamplesFile s;
  s.calibration.unit_system = "dimensionless";
  s.calibration.d = 1;
  s.calibration.rho_p = 1;
  s.calibration.rho_f = 0.5;
  s.calibration.g = 1;
  core::Table& t = s.table;
  auto& p = t.AddColumn("particle", "1", true).values;
  auto& f = t.AddColumn("frame", "frame", true).values;
  auto& tt = t.AddColumn("t", "d/U").values;
  auto& x = t.AddColumn("x", "d").values;
  auto& z = t.AddColumn("z", "d").values;
  auto& vx = t.AddColumn("vx", "U").values;
  auto& vz = t.AddColumn("vz", "U").values;
  std::vector<double>* m = with_mass ? &t.AddColumn("mass", "rho_p d^3").values : nullptr;
  for (const Row& r : rows) {
    p.push_back(r.particle);
    f.push_back(r.frame);
    tt.push_back(r.frame);
    x.push_back(0);
    z.push_back(r.z);
    vx.push_back(1);
    vz.push_back(r.vz);
    if (m) m->push_back(r.mass);
  }
  return s;
}

}  // namespace splash::compare::testing

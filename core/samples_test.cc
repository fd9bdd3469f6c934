#include "core/samples.h"

#include <gtest/gtest.h>

namespace splash::core {
namespace {

SamplesFile MakeSamples() {
  SamplesFile s;
  s.calibration.d = 2.3e-4;
  s.calibration.frame_rate = 2000;
  Table& t = s.table;
  t.AddColumn("particle", "1", {0, 0, 1}, true);
  t.AddColumn("frame", "frame", {4, 5, 4}, true);
  t.AddColumn("t", "s", {0.002, 0.0025, 0.002});
  t.AddColumn("x", "m", {0.01, 0.011, 0.02});
  t.AddColumn("z", "m", {0.002, 0.0021, 0.003});
  t.AddColumn("vx", "m/s", {2.0, 2.1, 3.0});
  t.AddColumn("vz", "m/s", {0.3, 0.2, -0.4});
  return s;
}

TEST(SamplesTest, Hdf5AndCsvRoundTrip) {
  SamplesFile s = MakeSamples();
  Provenance p = Provenance::Current("test", "");
  for (const char* name : {"splash_samples.h5", "splash_samples.csv"}) {
    auto path = std::filesystem::temp_directory_path() / name;
    Status w = std::string(name).ends_with(".h5") ? WriteSamplesHdf5(path, s, p)
                                                  : WriteSamplesCsv(path, s, p);
    ASSERT_TRUE(w) << w.error().message;
    auto r = ReadSamples(path);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->table.Get("vz").values, s.table.Get("vz").values) << name;
    EXPECT_EQ(r->calibration.d, s.calibration.d) << name;
    EXPECT_EQ(r->calibration.frame_rate, 2000) << name;
  }
}

TEST(SamplesTest, RejectsMissingUnitsAndWrongUnits) {
  SamplesFile s = MakeSamples();
  s.table.Get("vz").unit = "";
  Status st = ValidateSamples(s.table, s.calibration, "f.h5");
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().message, "f.h5: column 'vz' has no unit");
  s.table.Get("vz").unit = "px/frame";
  st = ValidateSamples(s.table, s.calibration, "f.h5");
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("expected 'm/s'"), std::string::npos);
}

TEST(SamplesTest, RejectsCsvWithoutCalibration) {
  auto path = std::filesystem::temp_directory_path() / "splash_nocal.csv";
  ASSERT_TRUE(WriteCsv(MakeSamples().table, path));
  auto r = ReadSamples(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no '# calibration:' line"), std::string::npos);
}

TEST(SamplesTest, CalibrationValidateNamesField) {
  Calibration c;
  c.d = 1e-4;
  c.rho_p = 1.0;
  auto st = c.Validate();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("rho_p must exceed rho_f"), std::string::npos);
  c.rho_p = 2650;
  EXPECT_TRUE(c.Validate());
  EXPECT_NEAR(c.g_reduced(), 9.81 * (1 - 1.2 / 2650), 1e-12);
}

}  // namespace
}  // namespace splash::core

namespace splash::core {
namespace {

TEST(SampleColumnSpecs, UnitsAndIntegersFollowTheFormat) {
  Calibration si;
  si.d = 230e-6;
  const auto specs = SampleColumnSpecs(
      {"particle", "frame", "t", "z", "z_over_d", "vz", "flux", "flags", "unknown"}, si);
  ASSERT_EQ(specs.size(), 9u);
  const char* units[] = {"1", "frame", "s", "m", "1", "m/s", "counts", "1", ""};
  const bool integer[] = {true, true, false, false, false, false, false, true, false};
  for (size_t k = 0; k < specs.size(); ++k) {
    EXPECT_EQ(specs[k].unit, units[k]) << specs[k].name;
    EXPECT_EQ(specs[k].integer, integer[k]) << specs[k].name;
  }
  Calibration dem = si;
  dem.unit_system = "dimensionless";
  EXPECT_EQ(SampleColumnSpecs({"vz"}, dem)[0].unit, "U");
}

// ReadFluxSamples: without a flux column kData naming who needed it; with one, the table's own
// columns and the calibration's d.
TEST(SamplesTest, ReadFluxSamplesNeedsTheFluxColumn) {
  SamplesFile s = MakeSamples();
  auto none = ReadFluxSamples(s, "the test");
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::kData);
  EXPECT_NE(none.error().message.find("the test"), std::string::npos) << none.error().message;
  s.table.AddColumn("flux", "counts", {10, 12, 30});
  auto c = ReadFluxSamples(s, "the test");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(&c->z, &s.table.Get("z").values);
  EXPECT_EQ(&c->vx, &s.table.Get("vx").values);
  EXPECT_EQ(&c->vz, &s.table.Get("vz").values);
  EXPECT_EQ(c->flux, s.table.Find("flux"));
  EXPECT_EQ(c->d, 2.3e-4);
}

}  // namespace
}  // namespace splash::core

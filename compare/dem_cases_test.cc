#include "compare/dem_cases.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>

#include "compare/synthetic_samples.h"
#include "core/samples.h"

namespace splash::compare {
namespace {

namespace fs = std::filesystem;

// A finished case folder's summary.json as `splash dem run` writes it (docs/formats/dem.md),
// with round numbers; `t1` is the method-of-planes T1 error.
std::string SummaryJson(double t1, bool with_energy = true) {
  std::string j = fmt::format(R"({{
  "s": 2, "Re": 10, "theta": 0.24, "theta_t": 0.12, "particles": 130, "time": 120,
  "Q": {{"value": 0.5, "se": 0.05, "unit": "rho_p d U"}},
  "M": {{"value": 0.25, "se": 0.01}},
  "transport_sustained": true,
  "steady_state": {{"steady": true, "method_of_planes_T1_max_error": {},
                    "method_of_planes_T2_max_error": 0.01,
                    "stress_closure_max_relative_error": 0.015}})",
                              t1);
  if (with_energy) {
    j += R"(,
  "energy_balance": {"E1_residual_beyond_3se": 0.0, "E2_residual_beyond_3se": 0.05,
                     "E2c_residual_beyond_3se": 0.01, "gamma_13d_mass_weighted": 0.003,
                     "gamma_13d_mass_weighted_se": 0.0004, "gamma_13d_number_weighted": 0.002,
                     "P_coll_above_minus_4d": 0.3, "P_coll_above_minus_4d_se": 0.02,
                     "P_coll_whole_range": 0.4, "P_coll_whole_range_se": 0.03,
                     "E1_residual_over_peak": 0.02, "E2_residual_over_peak": 0.04,
                     "Txx_over_Tzz_0_2d_above_bed": null})";
  }
  return j + "\n}\n";
}

fs::path CaseDir(const std::string& name, const std::string& summary) {
  const fs::path dir =
      fs::temp_directory_path() / fmt::format("splash_dem_case_{}", getpid()) / name;
  fs::create_directories(dir);
  if (!summary.empty()) std::ofstream(dir / "summary.json") << summary;
  return dir;
}

GammaOptions FewResamples() {
  GammaOptions g;
  g.resamples = 1999;
  g.threads = 1;
  return g;
}

TEST(ReadDemCaseTest, ReadsEverySummaryField) {
  const fs::path dir = CaseDir("bedload_2", SummaryJson(0.02));
  auto r = ReadDemCase(dir, FewResamples());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->name, "bedload_2");
  EXPECT_EQ(r->particles, 130);
  // Every number of the summary, as written.
  struct Field {
    const char* name;
    double DemCaseRow::*member;
    double want;
  };
  const Field fields[] = {
      {"s", &DemCaseRow::s, 2},
      {"Re", &DemCaseRow::Re, 10},
      {"time", &DemCaseRow::time, 120},
      {"Q", &DemCaseRow::Q, 0.5},
      {"Q_se", &DemCaseRow::Q_se, 0.05},
      {"M", &DemCaseRow::M, 0.25},
      {"M_se", &DemCaseRow::M_se, 0.01},
      {"T1", &DemCaseRow::t1_error, 0.02},
      {"T2", &DemCaseRow::t2_error, 0.01},
      {"T3", &DemCaseRow::stress_closure_error, 0.015},
      {"E2 excess", &DemCaseRow::e2_excess, 0.05},
      {"P_coll", &DemCaseRow::p_coll_all, 0.4},
      {"P_coll se", &DemCaseRow::p_coll_all_se, 0.03},
      {"P_coll -4d", &DemCaseRow::p_coll_above_minus4, 0.3},
      {"gamma mass", &DemCaseRow::gamma_mass_run, 0.003},
      {"gamma number", &DemCaseRow::gamma_number_run, 0.002},
  };
  for (const Field& f : fields) EXPECT_EQ((*r).*f.member, f.want) << f.name;
  EXPECT_EQ(r->theta_ratio, 0.24 / 0.12);
  EXPECT_TRUE(r->steady);
  EXPECT_TRUE(r->sustained);
  EXPECT_TRUE(std::isnan(r->anisotropy_near_bed)) << "null reads as NaN";
  // The tolerances are inclusive: T1 at 2 % and E2 at 5 % still close.
  EXPECT_TRUE(r->closure_ok);
  // Without samples.h5 the row stays, without gamma intervals, saying why.
  EXPECT_TRUE(std::isnan(r->gamma_mass));
  EXPECT_NE(r->note.find("no gamma interval"), std::string::npos) << r->note;
  fs::remove_all(dir.parent_path());
}

TEST(ReadDemCaseTest, AClosureBeyondItsToleranceFails) {
  const fs::path dir = CaseDir("t1_off", SummaryJson(0.0201));
  auto r = ReadDemCase(dir, FewResamples());
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->closure_ok);
  DemCaseTolerances loose;
  loose.t1 = 0.03;
  EXPECT_TRUE(ReadDemCase(dir, FewResamples(), loose)->closure_ok);
  fs::remove_all(dir.parent_path());
}

TEST(ReadDemCaseTest, SamplesGiveTheGammaIntervals) {
  const fs::path dir = CaseDir("with_samples", SummaryJson(0.01));
  SyntheticSamplesOptions so;
  so.tracks = 200;
  so.frames = 400;
  auto samples = GenerateSyntheticSamples(so);
  ASSERT_TRUE(samples) << samples.error().message;
  ASSERT_TRUE(
      core::WriteSamplesHdf5(dir / "samples.h5", *samples, core::Provenance::Current("test", "")));
  auto r = ReadDemCase(dir, FewResamples());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(std::isfinite(r->gamma_mass));
  EXPECT_TRUE(std::isfinite(r->gamma_number));
  EXPECT_GT(r->gamma_samples, 0);
  if (std::isfinite(r->gamma_mass_lo)) {
    EXPECT_LE(r->gamma_mass_lo, r->gamma_mass);
    EXPECT_GE(r->gamma_mass_hi, r->gamma_mass);
  }
  fs::remove_all(dir.parent_path());
}

TEST(ReadDemCaseTest, UnfinishedOrBrokenCasesNameTheFolderAndField) {
  const fs::path unfinished = CaseDir("unfinished", "");
  auto r = ReadDemCase(unfinished, FewResamples());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, core::ErrorCode::kData);
  EXPECT_NE(r.error().message.find("has not finished"), std::string::npos);
  EXPECT_NE(r.error().message.find(unfinished.string()), std::string::npos);
  r = ReadDemCase(CaseDir("no_energy", SummaryJson(0.01, false)), FewResamples());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("missing field 'energy_balance'"), std::string::npos)
      << r.error().message;
  r = ReadDemCase(CaseDir("not_json", "{\"s\": "), FewResamples());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("unreadable JSON"), std::string::npos) << r.error().message;
  fs::remove_all(unfinished.parent_path());
}

}  // namespace
}  // namespace splash::compare

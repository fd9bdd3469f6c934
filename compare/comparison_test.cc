#include "compare/comparison.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "compare/comparison_report.h"
#include "compare/gamma_estimator.h"
#include "compare/synthetic_samples.h"
#include "compare/test_util.h"
#include "core/samples.h"
#include "sim/run_case.h"
#include "tracking/track_pipeline.h"

namespace splash::compare {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path Dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void Write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Two SI samples files with exactly known gamma, and a tiny finished DEM case (not steady).
struct Fixture {
  fs::path dir, fine, coarse, dem;
};

Fixture MakeFixture() {
  Fixture f;
  f.dir = Dir("splash_compare_test");
  SyntheticSamplesOptions o;
  o.tracks = 200;
  o.frames = 1500;
  o.seed = 4;
  auto a = GenerateSyntheticSamples(o);
  o.seed = 5;
  o.mu = 0.05;
  auto b = GenerateSyntheticSamples(o);
  EXPECT_TRUE(a && b);
  f.fine = f.dir / "fine.h5";
  f.coarse = f.dir / "coarse.h5";
  EXPECT_TRUE(core::WriteSamplesHdf5(f.fine, *a, core::Provenance::Current("test", "")));
  EXPECT_TRUE(core::WriteSamplesHdf5(f.coarse, *b, core::Provenance::Current("test", "")));
  sim::TransportOptions t;
  t.s = 2;
  t.length_x = 12;
  t.bed_depth = 3;
  t.fluid_height = 60;
  t.profile_height = 30;
  t.spinup_time = 5;
  t.averaging_time = 5;
  t.threads = 1;
  t.seed = 7;
  sim::CaseOptions co;
  co.dir = f.dem = f.dir / "dem_case";
  co.paraview = false;
  co.figures = false;
  auto run = sim::RunCase(t.Resolved(), co);
  EXPECT_TRUE(run && run->finished);
  return f;
}

TEST(CampaignTest, BadCampaignsNameTheRunAndTheProblem) {
  const fs::path d = Dir("splash_campaign_bad");
  Write(d / "s.h5", "");
  auto expect = [&](const std::string& text, const std::string& part) {
    Write(d / "c.toml", text);
    auto c = LoadCampaign(d / "c.toml");
    ASSERT_FALSE(c) << text;
    EXPECT_THAT(c.error().message, HasSubstr(part)) << text;
    EXPECT_THAT(c.error().message, HasSubstr("c.toml"));
  };
  expect("[[run]]\nlabel = \"fine\"\nsamples = \"s.h5\"\nu_star = 0.3\n", "no threshold u*_t");
  expect("[[run]]\nlabel = \"fine\"\nsamples = \"missing.h5\"\nu_star_t = 0.2\n", "missing.h5");
  expect("[[run]]\nlabel = \"fine\"\nframes = \"s.h5\"\nu_star_t = 0.2\n", "no calibration");
  expect("[[run]]\nlabel = \"fine\"\nu_star_t = 0.2\n", "exactly one of samples");
  expect("[[run]]\nlabel = \"fine\"\nsamples = \"s.h5\"\nu_star_t = 0.2\nustar = 1\n", "ustar");
  expect("[dem]\nsweep = \"nowhere\"\n", "nowhere");
  expect("[dem]\ncases = [\"nowhere\"]\n", "nowhere");
  expect("title = \"x\"\n", "nothing to compare");
  expect("[thresholds]\nfine = -1\n[[run]]\nlabel = \"fine\"\nsamples = \"s.h5\"\n",
         "thresholds.fine");
}

TEST(ComparisonTest, ExperimentAndDemOnOneAxisWithFlagsAndReport) {
  const Fixture f = MakeFixture();
  Write(f.dir / "campaign.toml",
        "title = \"test campaign\"\n[thresholds]\nfine = 0.2\ncoarse = 0.25\n"
        "[[run]]\nlabel = \"fine\"\nname = \"f1\"\nsamples = \"fine.h5\"\nu_star = 0.3\n"
        "[[run]]\nlabel = \"coarse\"\nsamples = \"coarse.h5\"\nu_star = 0.3\n"
        "[dem]\ncases = [\"dem_case\"]\n");
  auto c = LoadCampaign(f.dir / "campaign.toml");
  ASSERT_TRUE(c) << c.error().message;
  ASSERT_EQ(c->runs.size(), 2u);
  EXPECT_EQ(c->runs[1].name, "coarse_1");
  EXPECT_DOUBLE_EQ(c->runs[1].u_star_t, 0.25);
  std::vector<ExperimentInput> in;
  for (const auto& r : c->runs) {
    ExperimentInput e;
    e.run = r;
    e.samples = r.samples;
    in.push_back(e);
  }
  // The first run carries the summary.json that splash track writes.
  tracking::TrackSummary ts;
  ts.frames = 10;
  ts.detections = 50;
  ts.tracks = 12;
  ts.tracks_kept = 9;
  ts.samples = 100;
  ts.flagged = 3;
  ts.link.links = 120;
  ts.link.gap_links = 7;
  ts.median_sigma_vz = 0.0015;
  Write(f.dir / "track_summary.json", ts.ToJson());
  in[0].track_summary = f.dir / "track_summary.json";
  GammaOptions g;
  g.resamples = 1999;
  auto cmp = BuildComparison(in, c->dem_cases, g);
  ASSERT_TRUE(cmp) << cmp.error().message;
  ASSERT_EQ(cmp->tracking.size(), 2u);
  const TrackingQuality& tq = cmp->tracking[0];
  EXPECT_TRUE(tq.available);
  EXPECT_EQ(tq.frames, 10);
  EXPECT_EQ(tq.detections, 50);
  EXPECT_EQ(tq.tracks_kept, 9);
  EXPECT_EQ(tq.samples, 100);
  EXPECT_EQ(tq.flagged, 3);
  EXPECT_EQ(tq.links, 120);
  EXPECT_EQ(tq.gap_links, 7);
  EXPECT_DOUBLE_EQ(tq.median_sigma_vz, 0.0015);
  ASSERT_EQ(cmp->points.size(), 4u);  // two runs, the DEM case mass- and number-weighted
  const ComparePoint& p = cmp->points[0];
  EXPECT_DOUBLE_EQ(p.theta_ratio, (0.3 / 0.2) * (0.3 / 0.2));
  EXPECT_DOUBLE_EQ(cmp->points[1].theta_ratio, (0.3 / 0.25) * (0.3 / 0.25));
  // The same estimate as splash gamma on the file.
  auto direct = EstimateGamma(*core::ReadSamples(f.fine), g);
  ASSERT_TRUE(direct);
  EXPECT_DOUBLE_EQ(p.gamma, direct->gamma);
  EXPECT_DOUBLE_EQ(p.lo, direct->time_block_t.lo);
  EXPECT_DOUBLE_EQ(p.gamma_dimensionless, direct->gamma_dimensionless);
  EXPECT_NEAR(p.lo_dimensionless / p.gamma_dimensionless, p.lo / p.gamma, 1e-12);
  EXPECT_EQ(p.unit, "m^2/s^3");
  EXPECT_FALSE(p.flagged);
  // The short DEM case is not steady: flagged, with the reason, never a good point.
  const ComparePoint& dm = cmp->points[2];
  EXPECT_TRUE(dm.model);
  EXPECT_EQ(dm.series, "DEM, mass-weighted");
  EXPECT_TRUE(dm.flagged);
  EXPECT_THAT(dm.note, HasSubstr("not steady"));
  // P^coll: the whole column is the headline (model.md 6.6 revision 2), read with its error.
  ASSERT_EQ(cmp->dem.size(), 1u);
  EXPECT_TRUE(std::isfinite(cmp->dem[0].p_coll_all_se));
  cmp->dem[0].p_coll_all = 0.456;  // distinct values, to see which the report puts first
  cmp->dem[0].p_coll_all_se = 0.0125;
  cmp->dem[0].p_coll_above_minus4 = 0.321;
  cmp->dem[0].p_coll_above_minus4_se = 0.02;
  const fs::path out = f.dir / "out";
  core::Provenance prov = core::Provenance::Current("test", "");
  ASSERT_TRUE(WriteComparison(out, c->title, *cmp, prov));
  const std::string md = Read(out / "report.md");
  EXPECT_THAT(md, HasSubstr("P^coll (whole column) | P^coll (z >= -4 d)"));
  EXPECT_THAT(md, HasSubstr("| 0.456 ± 0.025 | 0.321 ± 0.040 |"));
  for (const char* file :
       {"gamma_vs_theta.png", "gamma_vs_theta.svg", "gamma_vs_theta.pdf", "compare_points.csv",
        "compare_points.h5", "report.md", "report.html", "dem_figures/p_coll_vs_theta.png",
        "dem_figures/s2_fig1_dissipation.png"}) {
    EXPECT_TRUE(fs::exists(out / file)) << file;
  }
  const std::string html = Read(out / "report.html");
  EXPECT_THAT(html, HasSubstr("data:image/png;base64,iVBORw0KGgo"));  // an embedded PNG
  EXPECT_THAT(html, HasSubstr("f1"));
  EXPECT_THAT(html, HasSubstr("FLAGGED"));
  const std::string csv = Read(out / "compare_points.csv");
  EXPECT_THAT(csv, HasSubstr("\"fine\",\"f1\",m^2/s^3"));
  EXPECT_THAT(csv, HasSubstr("\"DEM, number-weighted\",\"dem_case\",U^3/d"));
}

TEST(ComparisonTest, DimensionlessExperimentFileIsMixedUnits) {
  const fs::path d = Dir("splash_compare_units");
  auto s =
      testing::MakeSamples({{0, 0, 9, 1.0}, {0, 1, 10, -1.0}, {1, 0, 12, 2.0}, {1, 1, 13, -0.5}});
  ASSERT_TRUE(core::WriteSamplesHdf5(d / "dimless.h5", s, core::Provenance::Current("t", "")));
  ExperimentInput e;
  e.run.name = "r1";
  e.run.label = "fine";
  e.run.u_star = 0.3;
  e.run.u_star_t = 0.2;
  e.samples = d / "dimless.h5";
  auto c = BuildComparison({e}, {}, GammaOptions{});
  ASSERT_FALSE(c);
  EXPECT_THAT(c.error().message, HasSubstr("mixed units"));
  EXPECT_THAT(c.error().message, HasSubstr("r1"));
}

TEST(ComparisonReport, Base64MatchesRfc4648Vectors) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64(std::string("\xff\x00\x80", 3)), "/wCA");
}

TEST(ComparisonReport, MarkdownTableBecomesHtml) {
  const std::string md = "| a | b<c |\n|---|---|\n| **x** | 1 & 2 |\n\nA note.\n";
  EXPECT_EQ(MarkdownTableToHtml(md),
            "<table>\n<tr><th> a </th><th> b&lt;c </th></tr>\n<tr><td> x </td><td> 1 &amp; 2 "
            "</td></tr>\n</table>\n<p>A note.</p>\n<table>\n</table>\n");
}

}  // namespace
}  // namespace splash::compare

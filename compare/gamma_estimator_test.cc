#include "compare/gamma_estimator.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "compare/synthetic_samples.h"
#include "compare/test_util.h"

namespace splash::compare {
namespace {

using ::testing::HasSubstr;
using testing::MakeSamples;
using testing::Row;

constexpr double kExactTol = 1e-14;

GammaOptions Fast() {
  GammaOptions o;
  o.resamples = 1999;
  return o;
}

TEST(GammaEstimatorTest, ExactGammaOnHandComputedSamples) {
  // In-window vz = 1, -2, 0.5, 3: sum v^3 = 20.125, sum v^2 = 14.25; g~ = 1/2.
  auto s = MakeSamples({{0, 0, 9, 1.0},
                        {0, 1, 10, -2.0},
                        {1, 0, 12, 0.5},
                        {1, 1, 17.9, 3.0},
                        {2, 0, 3, 100.0},
                        {2, 1, 25, -100.0}});
  auto r = EstimateGamma(s, Fast());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_NEAR(r->gamma, -0.25 * 20.125 / 14.25, kExactTol);
  EXPECT_EQ(r->n_samples, 4u);
  EXPECT_EQ(r->n_tracks, 2u);
  // gamma* = gamma / (g~ sqrt((s-1) g d)) = gamma / 0.5.
  EXPECT_NEAR(r->gamma_dimensionless, r->gamma / 0.5, kExactTol);
}

TEST(GammaEstimatorTest, WindowIsOpenAtBothEnds) {
  auto s = MakeSamples({{0, 0, 8.0, 5.0},
                        {0, 1, 18.0, 7.0},
                        {1, 0, 8.000001, 1.0},
                        {2, 0, 17.999999, -1.0},
                        {3, 0, 10, 2.0}});
  auto r = EstimateGamma(s, Fast());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->n_samples, 3u);
  EXPECT_NEAR(r->gamma, -0.25 * (1 - 1 + 8) / (1 + 1 + 4), kExactTol);
}

TEST(GammaEstimatorTest, CustomWindow) {
  auto s = MakeSamples({{0, 0, 2, 1.0}, {1, 0, 4, 2.0}, {2, 0, 10, 3.0}});
  GammaOptions o = Fast();
  o.z_lo = 1;
  o.z_hi = 5;
  auto r = EstimateGamma(s, o);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->gamma, -0.25 * 9.0 / 5.0, kExactTol);
}

TEST(GammaEstimatorTest, NumberWeightingIgnoresAMassColumn) {
  auto s = MakeSamples({{0, 0, 9, 1.0, 2.0}, {1, 0, 10, -1.0, 1.0}, {2, 1, 11, 2.0, 0.5}}, true);
  auto r = EstimateGamma(s, Fast());
  ASSERT_TRUE(r) << r.error().message;
  // Number-weighted: sum v^3 = 1 - 1 + 8 = 8; sum v^2 = 1 + 1 + 4 = 6.
  EXPECT_NEAR(r->gamma, -0.25 * 8.0 / 6.0, kExactTol);
}

TEST(GammaEstimatorTest, MassWeighting) {
  auto s = MakeSamples({{0, 0, 9, 1.0, 2.0}, {1, 0, 10, -1.0, 1.0}, {2, 1, 11, 2.0, 0.5}}, true);
  GammaOptions o = Fast();
  o.weighting = Weighting::kMass;
  auto r = EstimateGamma(s, o);
  ASSERT_TRUE(r) << r.error().message;
  // sum m v^3 = 2 - 1 + 4 = 5; sum m v^2 = 2 + 1 + 2 = 5.
  EXPECT_NEAR(r->gamma, -0.25, kExactTol);
  auto nomass = MakeSamples({{0, 0, 9, 1.0}, {1, 0, 10, 2.0}});
  auto e = EstimateGamma(nomass, o);
  ASSERT_FALSE(e);
  EXPECT_THAT(e.error().message, HasSubstr("'mass' column"));
}

core::SamplesFile Synthetic(int tracks, int frames, uint64_t seed) {
  SyntheticSamplesOptions d;
  d.tracks = tracks;
  d.frames = frames;
  d.seed = seed;
  return *GenerateSyntheticSamples(d);
}

TEST(GammaEstimatorTest, IdenticalForOneAndTwoThreads) {
  auto s = Synthetic(300, 1500, 3);
  GammaOptions o = Fast();
  o.bca = true;
  o.threads = 1;
  auto a = EstimateGamma(s, o);
  o.threads = 2;
  auto b = EstimateGamma(s, o);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->time_block_t.lo, b->time_block_t.lo);
  EXPECT_EQ(a->time_block_t.hi, b->time_block_t.hi);
  EXPECT_EQ(a->trajectory_t.lo, b->trajectory_t.lo);
  EXPECT_EQ(a->trajectory_percentile.hi, b->trajectory_percentile.hi);
  EXPECT_EQ(a->time_block_bca.lo, b->time_block_bca.lo);
}

TEST(GammaEstimatorTest, SeedControlsResamplesOnly) {
  auto s = Synthetic(300, 1500, 4);
  GammaOptions o = Fast();
  auto a = EstimateGamma(s, o);
  auto b = EstimateGamma(s, o);
  o.seed = 99;
  auto c = EstimateGamma(s, o);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->time_block_t.lo, b->time_block_t.lo);
  EXPECT_NE(a->time_block_t.lo, c->time_block_t.lo);
  EXPECT_EQ(a->gamma, c->gamma);
  EXPECT_NE(a->seeds.at("time_block"), a->seeds.at("trajectory"));
}

TEST(GammaEstimatorTest, IntervalsContainEstimateAndBlockLengthCoversLongestTrack) {
  auto s = Synthetic(500, 2000, 5);
  auto r = EstimateGamma(s, Fast());
  ASSERT_TRUE(r);
  EXPECT_LT(r->time_block_t.lo, r->gamma);
  EXPECT_GT(r->time_block_t.hi, r->gamma);
  EXPECT_LT(r->trajectory_t.lo, r->gamma);
  EXPECT_GE(r->block_length, r->longest_track);
  EXPECT_EQ(r->longest_track, 11);
  // Within-track correlation: trajectory SE clearly above the iid SE.
  EXPECT_GT(r->se_trajectory, 1.3 * r->se_iid);
  EXPECT_TRUE(r->warnings.empty()) << r->warnings.front();
}

TEST(GammaEstimatorTest, WarnsBelowThirtyBlocksAndFiftyTracks) {
  auto s = Synthetic(40, 200, 6);
  auto r = EstimateGamma(s, Fast());
  ASSERT_TRUE(r);
  ASSERT_LT(r->n_blocks, 30u);
  EXPECT_THAT(r->warnings, ::testing::Contains(HasSubstr("time blocks (< 30)")));
  EXPECT_THAT(r->warnings, ::testing::Contains(HasSubstr("40 tracks (< 50)")));
}

TEST(GammaEstimatorTest, NoTimeBlockIntervalAtThreeBlocksOrFewer) {
  // 3 blocks of 10 frames; each track within a block.
  std::vector<Row> rows;
  for (int p = 0; p < 30; ++p) {
    for (int k = 0; k < 3; ++k) rows.push_back({p, (p % 3) * 10 + k, 10, (p % 7) - 3.0 + 0.1 * k});
  }
  GammaOptions o = Fast();
  o.block_length = 10;
  auto r = EstimateGamma(MakeSamples(rows), o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->n_blocks, 3u);
  EXPECT_FALSE(r->time_block_t.available);
  EXPECT_TRUE(r->trajectory_t.available);
  EXPECT_THAT(r->warnings, ::testing::Contains(HasSubstr("no time-block interval")));
}

TEST(GammaEstimatorTest, BadInputGivesErrorsWithCounts) {
  auto none = MakeSamples({{0, 0, 2, 1.0}, {1, 0, 30, 1.0}});
  auto r = EstimateGamma(none, Fast());
  ASSERT_FALSE(r);
  EXPECT_THAT(r.error().message, HasSubstr("no samples in the window 8 < z/d < 18 (2 rows read"));

  auto one = MakeSamples({{0, 0, 9, 1.0}, {0, 1, 10, 2.0}});
  r = EstimateGamma(one, Fast());
  ASSERT_FALSE(r);
  EXPECT_THAT(r.error().message, HasSubstr("1 track(s)"));

  auto zero = MakeSamples({{0, 0, 9, 0.0}, {1, 0, 10, 0.0}});
  r = EstimateGamma(zero, Fast());
  ASSERT_FALSE(r);
  EXPECT_THAT(r.error().message, HasSubstr("zero (or negative) denominator"));

  auto nan = MakeSamples({{0, 0, 9, 1.0}, {1, 0, 10, NAN}, {2, 1, 11, 2.0}, {3, 1, NAN, 1.0}});
  r = EstimateGamma(nan, Fast());
  ASSERT_FALSE(r);
  EXPECT_THAT(r.error().message, HasSubstr("2 of 4 rows have NaN"));
  EXPECT_THAT(r.error().message, HasSubstr("first at row 1"));
  GammaOptions o = Fast();
  o.drop_nan = true;
  r = EstimateGamma(nan, o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->n_rejected_nan, 2u);
  EXPECT_EQ(r->n_samples, 2u);
  EXPECT_NEAR(r->gamma, -0.25 * 9.0 / 5.0, kExactTol);
}

TEST(GammaEstimatorTest, RejectsSamplesWithoutUnits) {
  auto s = MakeSamples({{0, 0, 9, 1.0}, {1, 0, 10, 2.0}});
  s.table.Get("vz").unit = "";
  auto r = EstimateGamma(s, Fast());
  ASSERT_FALSE(r);
  EXPECT_THAT(r.error().message, HasSubstr("column 'vz' has no unit"));
}

TEST(GammaEstimatorTest, NoiseCorrectionSubtractsVariance) {
  auto s = MakeSamples({{0, 0, 9, 1.0}, {1, 0, 10, -2.0}, {2, 1, 11, 3.0}});
  s.table.AddColumn("sigma_vz", "U", {0.5, 0.5, 0.5});
  GammaOptions o = Fast();
  o.noise_correction = true;
  auto r = EstimateGamma(s, o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_NEAR(r->gamma, -0.25 * 20.0 / (14.0 - 0.75), kExactTol);
  EXPECT_NEAR(r->sigma_vz_rms, 0.5, kExactTol);
}

TEST(GammaEstimatorTest, OptionsValidateNamesField) {
  GammaOptions o;
  o.resamples = 100;
  auto st = o.Validate();
  ASSERT_FALSE(st);
  EXPECT_THAT(st.error().message, HasSubstr("resamples must be >= 1999"));
  o = GammaOptions();
  o.z_lo = 20;
  EXPECT_FALSE(o.Validate());
}

TEST(GammaEstimatorTest, PoolingOffsetsTracksAndFrames) {
  auto a = MakeSamples({{0, 0, 9, 1.0}, {1, 0, 10, -2.0}});
  auto b = MakeSamples({{0, 0, 9, 0.5}, {1, 0, 10, 3.0}});
  auto pooled = PoolSamples({a, b});
  ASSERT_TRUE(pooled);
  auto r = EstimateGamma(*pooled, Fast());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->n_tracks, 4u);
  EXPECT_NEAR(r->gamma, -0.25 * 20.125 / 14.25, kExactTol);
  b.calibration.d = 2;
  EXPECT_FALSE(PoolSamples({a, b}));
}

TEST(GammaEstimatorTest, BlockSeAddsTheBlockAutocorrelationsByHand) {
  // One single-sample track per frame, blocks of one frame: the block influence totals are
  // e_b = vz^3 - R vz^2 in frame order. A slow oscillation gives positive r1 + r2.
  std::vector<double> vz;
  for (int f = 0; f < 20; ++f) vz.push_back(1.5 + std::sin(2 * M_PI * f / 10));
  std::vector<Row> rows;
  for (size_t f = 0; f < vz.size(); ++f)
    rows.push_back({static_cast<int>(f), static_cast<int>(f), 10, vz[f]});
  double sy = 0, sx = 0;
  for (double v : vz) {
    sy += v * v * v;
    sx += v * v;
  }
  const double R = sy / sx;
  std::vector<double> e;
  for (double v : vz) e.push_back(v * v * v - R * v * v);
  double s0 = 0, s1 = 0, s2 = 0;
  for (size_t b = 0; b < e.size(); ++b) {
    s0 += e[b] * e[b];
    if (b + 1 < e.size()) s1 += e[b] * e[b + 1];
    if (b + 2 < e.size()) s2 += e[b] * e[b + 2];
  }
  GammaOptions o = Fast();
  o.block_length = 1;
  o.block_se_lags = 0;
  auto plain = EstimateGamma(MakeSamples(rows), o);
  ASSERT_TRUE(plain) << plain.error().message;
  EXPECT_EQ(plain->block_se_factor, 1.0);
  EXPECT_NEAR(plain->block_lag1, s1 / s0, 1e-12);
  ASSERT_GT(s1 + s2, 0);
  o.block_se_lags = 2;
  auto corrected = EstimateGamma(MakeSamples(rows), o);
  ASSERT_TRUE(corrected);
  const double factor = std::sqrt(1 + 2 * (s1 + s2) / s0);
  EXPECT_NEAR(corrected->block_se_factor, factor, 1e-12);
  EXPECT_NEAR(corrected->se_time_block, factor * plain->se_time_block, 1e-12);
  // The interval scales with the SE (same resamples, same pivots).
  EXPECT_NEAR(corrected->time_block_t.hi - corrected->time_block_t.lo,
              factor * (plain->time_block_t.hi - plain->time_block_t.lo), 1e-9);
  o.block_se_lags = 1;
  auto one = EstimateGamma(MakeSamples(rows), o);
  ASSERT_TRUE(one);
  EXPECT_NEAR(one->block_se_factor, std::sqrt(std::max(1.0, 1 + 2 * s1 / s0)), 1e-12);
  // Alternating signs: negative autocorrelation never narrows the interval.
  std::vector<Row> alt;
  for (int f = 0; f < 16; ++f) alt.push_back({f, f, 10, (f % 2 ? -1.0 : 1.0) * (1 + 0.1 * f)});
  o.block_se_lags = 2;
  auto a = EstimateGamma(MakeSamples(alt), o);
  ASSERT_TRUE(a);
  EXPECT_LT(a->block_lag1, 0);
  EXPECT_EQ(a->block_se_factor, 1.0);
  o.block_se_lags = 11;
  EXPECT_FALSE(EstimateGamma(MakeSamples(alt), o));
}

}  // namespace
}  // namespace splash::compare

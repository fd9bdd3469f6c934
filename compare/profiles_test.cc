#include "compare/profiles.h"

#include <gtest/gtest.h>

#include <cmath>

#include "compare/test_util.h"

namespace splash::compare {
namespace {

using testing::MakeSamples;

TEST(ProfilesTest, HandComputedBins) {
  // Bin [0,1): vz = 1, -1, 2 (3 samples); bin [2,3): vz = 0.5; frames 0..9 (10 frames).
  auto s = MakeSamples({{0, 0, 0.5, 1.0}, {1, 3, 0.2, -1.0}, {2, 9, 0.9, 2.0}, {3, 5, 2.5, 0.5}});
  ProfileOptions o;
  o.z_max = 4;
  o.resamples = 500;
  auto t = ComputeProfiles(s, o);
  ASSERT_TRUE(t) << t.error().message;
  ASSERT_EQ(t->num_rows(), 4u);
  EXPECT_EQ(t->Get("n_samples").values[0], 3);
  EXPECT_DOUBLE_EQ(t->Get("number_density").values[0], 3.0 / 10.0);
  EXPECT_DOUBLE_EQ(t->Get("vz2_mean").values[0], 2.0);
  EXPECT_DOUBLE_EQ(t->Get("vz3_mean").values[0], 8.0 / 3.0);
  EXPECT_DOUBLE_EQ(t->Get("T_zz").values[0], 2.0 - (2.0 / 3.0) * (2.0 / 3.0));
  EXPECT_DOUBLE_EQ(t->Get("T_xx").values[0], 0.0);  // vx = 1 everywhere
  EXPECT_DOUBLE_EQ(t->Get("gamma").values[0], -0.25 * 8.0 / 6.0);
  EXPECT_TRUE(std::isnan(t->Get("gamma").values[1]));
  EXPECT_DOUBLE_EQ(t->Get("gamma").values[2], -0.25 * 0.5);
  EXPECT_EQ(t->Get("z_mid").values[2], 2.5);
  EXPECT_EQ(t->Get("gamma").unit, "U^3/d");
  // The interval brackets the estimate where there is variation.
  EXPECT_LE(t->Get("vz2_mean_lo").values[0], 2.0);
  EXPECT_GE(t->Get("vz2_mean_hi").values[0], 2.0);
}

TEST(ProfilesTest, WeightingFollowsTheOption) {
  auto s = MakeSamples({{0, 0, 0.5, 1.0, 3.0}, {1, 1, 0.5, 2.0, 1.0}}, true);
  ProfileOptions o;
  o.z_max = 1;
  o.resamples = 200;
  auto number = ComputeProfiles(s, o);
  o.weighting = Weighting::kMass;
  auto mass = ComputeProfiles(s, o);
  ASSERT_TRUE(number && mass);
  EXPECT_DOUBLE_EQ(number->Get("vz2_mean").values[0], 2.5);
  EXPECT_DOUBLE_EQ(mass->Get("vz2_mean").values[0], (3.0 + 4.0) / 4.0);
}

TEST(ProfilesTest, RejectsBadOptions) {
  auto s = MakeSamples({{0, 0, 0.5, 1.0}});
  ProfileOptions o;
  o.bin_width = 0;
  auto t = ComputeProfiles(s, o);
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("bin_width"), std::string::npos);
}

}  // namespace
}  // namespace splash::compare

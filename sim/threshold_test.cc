#include "sim/threshold.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace splash::sim {
namespace {

TransportOptions SmallBed() {
  TransportOptions o;
  o.s = 2;
  o.Re = 10;
  o.length_x = 24;
  o.bed_depth = 5;
  o.fluid_height = 60;
  o.profile_height = 30;
  o.spinup_time = 20;
  o.averaging_time = 20;
  o.series_interval = 0.5;
  o.threads = 1;
  o.seed = 3;
  return o;
}

TEST(ThresholdTest, ContinueAtRestartsTheAveragesAndKeepsTheGrains) {
  TransportOptions o = SmallBed();
  o.theta_ratio = 2;
  o.spinup_time = 5;
  o.averaging_time = 5;
  auto run = TransportRun::Create(o);
  ASSERT_TRUE(run);
  EXPECT_FALSE(run->ContinueAt(0.1, 5, 5)) << "an unfinished run cannot continue";
  ASSERT_TRUE(run->Advance(run->total_steps(), nullptr));
  const auto grains = run->system().particles();
  const long end = run->step();
  ASSERT_TRUE(run->ContinueAt(0.15, 2, 3));
  EXPECT_DOUBLE_EQ(run->options().theta, 0.15);
  EXPECT_TRUE(run->series().Q.empty());
  EXPECT_EQ(run->energy().kinetic_samples(), 0);
  EXPECT_EQ(run->system().particles()[7].x, grains[7].x);
  EXPECT_EQ(run->step(), end);
  EXPECT_NEAR((run->total_steps() - end) * run->system().dt(), 5.0, 2 * run->system().dt());
  EXPECT_FALSE(run->ContinueAt(-1, 2, 3));
  // A continued rung checkpoints and resumes bit for bit.
  ASSERT_TRUE(run->Advance(300, nullptr));
  const auto path = std::filesystem::temp_directory_path() / "splash_continue_test.bin";
  ASSERT_TRUE(run->WriteCheckpoint(path));
  auto back = TransportRun::LoadCheckpoint(path);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_TRUE(run->Advance(run->total_steps(), nullptr));
  ASSERT_TRUE(back->Advance(back->total_steps(), nullptr));
  EXPECT_EQ(back->series().Q, run->series().Q);
  EXPECT_EQ(back->options().theta, 0.15);
  std::filesystem::remove(path);
}

TEST(ThresholdTest, BadLaddersNameTheProblem) {
  ThresholdOptions t;
  t.base = SmallBed();
  t.thetas = {0.2, 0.3, 0.1};
  auto r = FindThreshold(t, nullptr);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("descend"), std::string::npos);
  t.thetas = {0.2, 0.1};
  EXPECT_FALSE(FindThreshold(t, nullptr));
  t.thetas = {};
  t.base.s = 5;  // no reference threshold and no guess
  r = FindThreshold(t, nullptr);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("theta-guess"), std::string::npos);
}

}  // namespace
}  // namespace splash::sim

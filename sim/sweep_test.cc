#include "sim/sweep.h"

#include <gtest/gtest.h>

#include <fstream>

namespace splash::sim {
namespace {

namespace fs = std::filesystem;

fs::path Write(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p;
}

TEST(SweepTest, GridExpandsInOrderWithSetKeysAndExplicitCases) {
  const auto p = Write("splash_sweep_grid.toml",
                       "base = \"bedload.toml\"\njobs = 3\n"
                       "[set]\n\"time.averaging_time\" = 50\n"
                       "[grid]\n\"flow.s\" = [2, 2000]\n\"flow.theta_ratio\" = [1.5, 2, 3]\n"
                       "[[case]]\n\"flow.s\" = 2\n\"contact.tangential\" = \"cundall-strack\"\n"
                       "[[case]]\nname = \"my case\"\nseed = 3\n");
  auto s = LoadSweep(p);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->jobs, 3);
  EXPECT_EQ(s->base, p.parent_path() / "bedload.toml");
  ASSERT_EQ(s->cases.size(), 8u);
  EXPECT_EQ(s->cases[7].name, "my-case");
  EXPECT_EQ(s->cases[7].overlay, "time.averaging_time = 50\nseed = 3\n");
  EXPECT_EQ(s->cases[0].name, "s2_theta_ratio1.5");
  EXPECT_EQ(s->cases[1].name, "s2_theta_ratio2");
  EXPECT_EQ(s->cases[3].name, "s2000_theta_ratio1.5");
  EXPECT_EQ(s->cases[5].name, "s2000_theta_ratio3");
  EXPECT_EQ(s->cases[6].name, "s2_tangentialcundall-strack");
  EXPECT_EQ(s->cases[4].overlay, "time.averaging_time = 50\nflow.s = 2000\nflow.theta_ratio = 2\n");
  EXPECT_EQ(s->cases[6].overlay,
            "time.averaging_time = 50\nflow.s = 2\ncontact.tangential = \"cundall-strack\"\n");
  for (int i = 0; i < 8; ++i) EXPECT_EQ(s->cases[i].index, i);
}

TEST(SweepTest, BadSpecsNameTheFileAndKey) {
  auto expect_error = [](const std::string& text, const std::string& part) {
    auto s = LoadSweep(Write("splash_sweep_bad.toml", text));
    ASSERT_FALSE(s) << text;
    EXPECT_NE(s.error().message.find(part), std::string::npos) << s.error().message;
    EXPECT_NE(s.error().message.find("splash_sweep_bad.toml"), std::string::npos);
  };
  expect_error("[grid]\n\"flow.s\" = 2\n", "flow.s");
  expect_error("[grid]\n\"flow.s\" = []\n", "flow.s");
  expect_error("[grid]\n\"flow.s\" = [[1], [2]]\n", "flow.s");
  expect_error("jobs = 2\n", "no case");
  expect_error("jobz = 2\n[grid]\nseed = [1]\n", "jobz");
  expect_error("[grid]\nseed = [1, 1]\n", "seed1");
  expect_error("[grid\nseed = [1]\n", ":1:");
}

}  // namespace
}  // namespace splash::sim

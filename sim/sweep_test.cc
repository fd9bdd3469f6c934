#include "sim/sweep.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>

#include "sim/run_case.h"
#include "sim/test_cases.h"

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

// RunSweep: finished cases are skipped, checkpointed ones resumed, failures counted, the pool
// runs the rest (here each for a few steps, stopping with a checkpoint).
TEST(SweepTest, RunSweepRunsSkipsResumesAndCountsFailures) {
  const fs::path out = fs::temp_directory_path() / fmt::format("splash_run_sweep_{}", getpid());
  fs::remove_all(out);
  SweepSpec spec;
  for (const char* name : {"a", "b", "done", "broken"}) {
    SweepCase c;
    c.index = static_cast<int>(spec.cases.size());
    c.name = name;
    spec.cases.push_back(c);
  }
  TransportOptions o = SmallBedload();
  o.length_x = 12;
  o.bed_depth = 3;
  std::vector<SweepCaseConfig> configs(4, SweepCaseConfig{o.Resolved(), "seed = 7\n"});
  fs::create_directories(out / "done");
  std::ofstream(SummaryPath(out / "done")) << "{}";
  fs::create_directories(out / "broken");
  std::ofstream(CheckpointPath(out / "broken")) << "not a checkpoint";
  SweepRunOptions ro;
  ro.output_dir = out;
  ro.jobs = 2;
  ro.max_steps = 5;
  ro.run_cases = false;
  auto failed = RunSweep(spec, configs, ro);
  ASSERT_TRUE(failed) << failed.error().message;
  EXPECT_EQ(*failed, 0);
  EXPECT_FALSE(fs::exists(out / "a")) << "--summary-only runs nothing";
  ro.run_cases = true;
  failed = RunSweep(spec, configs, ro);
  ASSERT_TRUE(failed) << failed.error().message;
  EXPECT_EQ(*failed, 1) << "the broken checkpoint";
  for (const char* name : {"a", "b"}) {
    EXPECT_TRUE(fs::exists(CheckpointPath(out / name))) << name;
    EXPECT_FALSE(fs::exists(SummaryPath(out / name))) << name;
  }
  EXPECT_FALSE(fs::exists(CheckpointPath(out / "done")));
  // One task of a Slurm array: only that case.
  fs::remove_all(out / "a");
  fs::remove_all(out / "b");
  ro.task_index = 1;
  failed = RunSweep(spec, configs, ro);
  ASSERT_TRUE(failed);
  EXPECT_EQ(*failed, 0);
  EXPECT_FALSE(fs::exists(out / "a"));
  EXPECT_TRUE(fs::exists(CheckpointPath(out / "b")));
  // Inconsistent arguments.
  ro.task_index = 4;
  EXPECT_EQ(RunSweep(spec, configs, ro).error().code, core::ErrorCode::kInvalidArgument);
  ro.task_index = -1;
  configs.pop_back();
  EXPECT_EQ(RunSweep(spec, configs, ro).error().code, core::ErrorCode::kInvalidArgument);
  fs::remove_all(out);
}

}  // namespace
}  // namespace splash::sim

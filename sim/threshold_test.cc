#include "sim/threshold.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>

#include "core/table.h"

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

TEST(ThresholdTest, FitUsesTheLowestSustainedRungs) {
  // A load exactly linear near the threshold, Q = 0.9 (Theta - 0.1) up to Theta = 0.16, and
  // growing faster above (as Q does): the lowest three sustained rungs recover Theta_t = 0.1
  // exactly; all five are pulled away from it. The rung below the first dead one is ignored.
  ThresholdOptions o;
  ThresholdResult r;
  for (double th : {0.24, 0.19, 0.156, 0.132, 0.114, 0.096, 0.09}) {
    ThresholdRung g;
    g.theta = th;
    const double x = th - 0.1;
    g.Q = th > 0.1 ? 0.9 * x + (th > 0.16 ? 8 * (th - 0.16) * (th - 0.16) : 0) : 0;
    g.Q_se = 1e-3;
    g.M_moving = 0.03 + 0.8 * x;  // finite as transport stops
    g.M_moving_se = 1e-3;
    g.alive = th > 0.1 || th == 0.09;  // 0.09: after the dead rung, ignored
    r.rungs.push_back(g);
  }
  ASSERT_TRUE(FitThreshold(o, &r));
  EXPECT_EQ(o.fit, "Q");
  EXPECT_EQ(r.fitted_rungs, 3);
  EXPECT_NEAR(r.theta_t, 0.1, 1e-9);
  EXPECT_NEAR(r.slope, 0.9, 1e-9);
  EXPECT_DOUBLE_EQ(r.lowest_alive, 0.114);
  EXPECT_DOUBLE_EQ(r.highest_dead, 0.096);
  EXPECT_TRUE(r.confirmed);
  o.fit_rungs = 0;  // all five
  ASSERT_TRUE(FitThreshold(o, &r));
  EXPECT_EQ(r.fitted_rungs, 5);
  EXPECT_GT(std::fabs(r.theta_t - 0.1), 0.005);
  o.fit_rungs = 3;
  o.fit = "M_moving";  // extrapolates below the dead rung: not confirmed
  ASSERT_TRUE(FitThreshold(o, &r));
  EXPECT_NEAR(r.theta_t, 0.1 - 0.03 / 0.8, 1e-9);
  EXPECT_FALSE(r.confirmed);
  o.base.s = 2;
  o.fit_rungs = 1;
  auto v = o.Validate();
  ASSERT_FALSE(v);
  EXPECT_NE(v.error().message.find("fit_rungs"), std::string::npos) << v.error().message;
}

TEST(ThresholdTest, SmallBoxRungsAreLeftOutAndBothLoadsExtrapolated) {
  // model.md 5.4 revision 2: Q = 0.9 (Theta - 0.1) and M_moving = 0.03 + 0.8 (Theta - 0.1)
  // exactly; the lowest sustained rung has only 4 grains in flight on its 50 d box, and the rung
  // below it dies.
  ThresholdOptions o;
  ThresholdResult r;
  for (double th : {0.24, 0.19, 0.156, 0.132, 0.114, 0.096}) {
    ThresholdRung g;
    g.theta = th;
    g.Q = th > 0.1 ? 0.9 * (th - 0.1) : 0;
    g.Q_se = 1e-3;
    g.M_moving = 0.03 + 0.8 * (th - 0.1);
    g.M_moving_se = 1e-3;
    g.length_x = 50;
    g.n_fly = th == 0.114 ? 4 : 40;
    g.alive = th > 0.1;
    r.rungs.push_back(g);
  }
  ASSERT_TRUE(FitThreshold(o, &r));
  EXPECT_TRUE(r.rungs[4].small_box);
  EXPECT_FALSE(r.rungs[3].small_box);
  EXPECT_EQ(r.small_box_rungs, 1);
  EXPECT_DOUBLE_EQ(r.length_x_for_min_flying, 125);  // 50 d x 10 / 4
  EXPECT_EQ(r.fitted_rungs, 3);                      // 0.19, 0.156, 0.132
  EXPECT_NEAR(r.theta_t, 0.1, 1e-9);
  ASSERT_TRUE(r.q.ok && r.m_moving.ok);
  EXPECT_NEAR(r.m_moving.theta_t, 0.1 - 0.03 / 0.8, 1e-9);
  EXPECT_NEAR(r.theta_t_systematic, 0.03 / 0.8, 1e-9);
  // The dead rung follows a small-box rung: it proves nothing.
  EXPECT_TRUE(r.died_on_small_box);
  EXPECT_FALSE(r.confirmed);
  EXPECT_DOUBLE_EQ(r.highest_dead, 0.096);
  // With enough grains in flight the same rung is fitted and the death confirms.
  r.rungs[4].n_fly = 40;
  ASSERT_TRUE(FitThreshold(o, &r));
  EXPECT_EQ(r.small_box_rungs, 0);
  EXPECT_FALSE(r.died_on_small_box);
  EXPECT_TRUE(r.confirmed);
  // Every sustained rung on a small box: no fit, and the message names the L_x needed.
  for (auto& g : r.rungs) g.n_fly = 2;
  auto st = FitThreshold(o, &r);
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("L_x >= 250 d"), std::string::npos) << st.error().message;
}

// The study on a finished ladder's table (a refit): rungs with Q = 2 (Theta - 0.1) exactly give
// Theta_t = 0.1, and the folder gets threshold.json and the figure.
TEST(ThresholdTest, StudyRefitsAFinishedLadderIntoItsFolder) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / fmt::format("splash_threshold_study_{}", getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  core::Table t;
  const std::vector<double> theta = {0.3, 0.26, 0.22, 0.18, 0.09};
  auto col = [&](const char* name, auto value) {
    auto& c = t.AddColumn(name, "1");
    for (double th : theta) c.values.push_back(value(th));
  };
  col("theta", [](double th) { return th; });
  col("Q", [](double th) { return th > 0.1 ? 2 * (th - 0.1) : 0.0; });
  col("Q_se", [](double) { return 0.01; });
  col("M_moving", [](double th) { return th > 0.1 ? 3 * (th - 0.1) : 0.0; });
  col("M_moving_se", [](double) { return 0.01; });
  col("Q_last_quarter", [](double th) { return th > 0.1 ? 2 * (th - 0.1) : 0.0; });
  col("alive", [](double th) { return th > 0.1 ? 1.0 : 0.0; });
  col("N_fly", [](double) { return 50.0; });
  col("length_x", [](double) { return 24.0; });
  ASSERT_TRUE(core::WriteCsv(t, dir / "threshold_rungs.csv"));
  ThresholdStudyOptions so;
  so.ladder.base = SmallBed();
  so.ladder.thetas = theta;
  so.output_dir = dir;
  so.refit = true;
  int started = 0;
  std::vector<double> seen;
  ThresholdProgress progress;
  progress.started = [&] { ++started; };
  progress.rung = [&](const ThresholdRung& r) { seen.push_back(r.theta); };
  auto res = RunThresholdStudy(so, progress);
  ASSERT_TRUE(res) << res.error().message;
  EXPECT_EQ(started, 1);
  EXPECT_EQ(seen, theta);
  EXPECT_NEAR(res->theta_t, 0.1, 1e-12);
  EXPECT_NEAR(res->m_moving.theta_t, 0.1, 1e-12);
  EXPECT_EQ(res->fitted_rungs, 3);
  EXPECT_DOUBLE_EQ(res->highest_dead, 0.09);
  EXPECT_TRUE(res->confirmed);
  EXPECT_TRUE(std::filesystem::exists(dir / "threshold.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "threshold.png"));
  const std::string text = FormatThresholdResult(*res, so);
  EXPECT_NE(text.find("Theta_t = 0.1 +- "), std::string::npos) << text;
  EXPECT_NE(text.find("first dead rung 0.09 (consistent with it within 2 se)"), std::string::npos)
      << text;
  EXPECT_EQ(FormatThresholdRung(res->rungs.front(), 10).substr(0, 11), "       0.3 ");
  EXPECT_EQ(ThresholdRungHeader().substr(0, 10), "     Theta");

  // A new ladder never mixes with this one's files; a refit needs a finished ladder.
  so.refit = false;
  auto refused = RunThresholdStudy(so, progress);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(started, 1) << "nothing started";
  std::filesystem::remove(dir / "threshold_rungs.csv");
  so.refit = true;
  refused = RunThresholdStudy(so, progress);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("--refit"), std::string::npos);
  // Invalid options are refused before the folder is touched.
  so.ladder.thetas = {0.1, 0.2, 0.3};
  EXPECT_EQ(RunThresholdStudy(so, progress).error().code, core::ErrorCode::kInvalidArgument);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace splash::sim

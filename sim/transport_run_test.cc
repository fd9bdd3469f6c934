#include "sim/transport_run.h"
#include "sim/dem_figures.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>

#include "sim/dem_output.h"
#include "sim/test_cases.h"

namespace splash::sim {
namespace {

// A small bedload run (s = 2, Theta = 2 Theta_t): a few seconds of CPU.
TransportOptions Tiny() {
  TransportOptions o = SmallBedload();
  o.length_x = 12;
  o.bed_depth = 3;
  o.spinup_time = 5;
  o.averaging_time = 5;
  o.series_interval = 0.5;
  o.snapshot_interval = 2;
  return o;
}

void ExpectSameState(const TransportRun& a, const TransportRun& b) {
  const auto& pa = a.system().particles();
  const auto& pb = b.system().particles();
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) {
    // Bit for bit, not within a tolerance.
    EXPECT_EQ(pa[i].x, pb[i].x) << i;
    EXPECT_EQ(pa[i].z, pb[i].z) << i;
    EXPECT_EQ(pa[i].vx, pb[i].vx) << i;
    EXPECT_EQ(pa[i].vz, pb[i].vz) << i;
    EXPECT_EQ(pa[i].omega, pb[i].omega) << i;
  }
  EXPECT_EQ(a.series().Q, b.series().Q);
  EXPECT_EQ(a.series().M, b.series().M);
  EXPECT_EQ(a.planes().P(0), b.planes().P(0));
  EXPECT_EQ(a.fluid().u(), b.fluid().u());
  EXPECT_EQ(a.energy().Serialise(), b.energy().Serialise());
  const auto ba = a.EnergyBlocks(), bb = b.EnergyBlocks();
  ASSERT_EQ(ba.size(), bb.size());
  for (size_t k = 0; k < ba.size(); ++k) EXPECT_EQ(ba[k].Serialise(), bb[k].Serialise()) << k;
  ASSERT_EQ(a.snapshots().size(), b.snapshots().size());
}

TEST(TransportRunTest, SteadyBedloadClosesTheMomentumBalance) {
  // s = 2 at Theta = 2 Theta_t: transport is sustained, the method-of-planes identity T1 holds
  // and fluid + granular shear stress equals the imposed stress above the bed (T3).
  // 120 d/U of averaging: with 60 the raw E2 / E2c residuals scatter 0.015-0.11 / up to 0.17
  // over seeds 7-12 (within 3 se, but above the 0.15 held below for seed 7); with 120, E2 is
  // 0.02-0.05 over seeds 7-10.
  TransportOptions o = SmallBedload();
  o.averaging_time = 120;
  auto run = TransportRun::Create(o);
  ASSERT_TRUE(run) << run.error().message;
  ASSERT_TRUE(run->Advance(run->total_steps(), nullptr));
  auto s = run->Summarise();
  ASSERT_TRUE(s) << s.error().message;
  std::printf("%s", FormatSummary(*s).c_str());
  EXPECT_GT(s->Q, 5 * s->Q_se) << "transport died out";
  EXPECT_TRUE(s->sustained);
  EXPECT_GT(s->M, 0.05);
  EXPECT_LT(s->t1_max_error, 0.03);
  // T3 with 60 d/U of averaging: 0.5-2.4 % over seeds 7-10 (model.md 5.2's 2 % is for runs long
  // enough to be steady); a broken stress balance is off by tens of per cent.
  EXPECT_LT(s->closure.max_relative_error, 0.03);
  EXPECT_NEAR(s->phi_b, 0.57, 0.05);  // random 2D packing of spheres with W = d (model.md 5.2)
  // Error blocks: kErrorBlocks blocks whose kinetic samples add up to the whole window, and
  // finite error bars on the collisional fraction.
  const auto blocks = run->EnergyBlocks();
  ASSERT_EQ(blocks.size(), static_cast<size_t>(TransportRun::kErrorBlocks));
  long samples = 0;
  for (const auto& b : blocks) samples += b.kinetic_samples();
  EXPECT_EQ(samples, run->energy().kinetic_samples());
  EXPECT_EQ(s->energy_blocks, TransportRun::kErrorBlocks);
  // Energy closures on this short run, relaxed tolerances (the full 5 % in the validation runs):
  // both exact pairings of model.md 6.5 close, each with its own contact heat flux. The raw E1
  // residual of a short run is mostly noise (6-42 % over seeds 7-10 at 60 d/U, 9-39 % at 120, all
  // within 3 se), so E1 is held to its excess beyond 3 se.
  EXPECT_LE(s->e1_excess, 0.05);
  EXPECT_LT(s->e2_residual, 0.15);
  EXPECT_LT(s->e2c_residual, 0.15);
  EXPECT_LE(s->e2_excess, 0.05);
  EXPECT_LE(s->e2c_excess, 0.05);
  EXPECT_GT(s->p_coll_above_minus4_se, 0);
  EXPECT_LT(s->p_coll_above_minus4_se, 0.2 * s->p_coll_above_minus4);
  // The figures of the run.
  const auto fig_dir = std::filesystem::temp_directory_path() / "splash_run_figures";
  std::filesystem::remove_all(fig_dir);
  std::filesystem::create_directories(fig_dir);
  const ProfileCurve curve = RunProfileCurve(*run, *s, "");
  ASSERT_TRUE(WriteProfileFigures(fig_dir, std::span(&curve, 1), {}));
  for (const char* f : {"fig1_dissipation", "fig2_heat_flux", "fig3_velocity", "fig4_anisotropy"}) {
    EXPECT_GT(std::filesystem::file_size(fig_dir / (std::string(f) + ".png")), 1000u) << f;
    EXPECT_TRUE(std::filesystem::exists(fig_dir / (std::string(f) + ".svg"))) << f;
  }
  // Plot units: Gamma in rho_p g~ U = s x the code value.
  const auto eb_code = run->energy().Compute(1.0 / s->s, run->exclusion_top());
  for (size_t k = 0; k < eb_code.z.size(); k += 7) {
    EXPECT_DOUBLE_EQ(curve.columns.at("gamma_coll_ii")[k], s->s * eb_code.gamma_coll_ii[k]);
    EXPECT_DOUBLE_EQ(curve.columns.at("z_above_bed")[k], eb_code.z[k] - s->z0);
  }
  // Above the transport layer the fluid carries all the stress.
  const auto zp = run->planes().heights();
  const auto tf = run->planes().tau_f();
  EXPECT_NEAR(tf.back(), s->theta / 2, 1e-12);
  // Fluctuation-energy closures (model.md 6.8) on a short run: printed, loosely bounded.
  const auto eb = run->energy().Compute(1.0 / 2, run->exclusion_top());
  std::printf("E1 %.3f E2 %.3f P^coll(z-z0 >= -4) %.3f P^coll(all) %.3f\n", eb.e1_residual,
              eb.e2_residual, s->p_coll_above_minus4, s->p_coll_all);
  for (size_t b = 0; b < eb.z.size(); b += 4) {
    if (eb.z[b] < run->exclusion_top() || eb.z[b] > s->z0 + 4) continue;
    std::printf("z-z0 %5.2f q_zzz %.3g rhs %.3g | q_zxx %.3g rhs %.3g | Gc_zz %.3g Gd_zz %.3g\n",
                eb.z[b] - s->z0, eb.q_t_zzz[b] + eb.q_c_zzz[b], eb.e1_rhs[b],
                eb.q_t_zxx[b] + eb.q_c_zxx[b], eb.e2_rhs[b], eb.gamma_coll_zz[b],
                eb.gamma_drag_zz[b]);
  }
}

// Runs `o` to `steps_before_end` steps before its end, checkpoints to `file` (in the temporary
// folder), reloads and finishes: the result must be `whole`'s, bit for bit.
void ExpectResumedRunIsTheSame(const TransportOptions& o, const TransportRun& whole,
                               long steps_before_end, const char* file) {
  auto first = TransportRun::Create(o);
  ASSERT_TRUE(first) << first.error().message;
  const long cut = first->total_steps() - steps_before_end;
  ASSERT_TRUE(first->Advance(cut, nullptr));
  const auto path = std::filesystem::temp_directory_path() / file;
  ASSERT_TRUE(first->WriteCheckpoint(path));
  auto resumed = TransportRun::LoadCheckpoint(path);
  ASSERT_TRUE(resumed) << resumed.error().message;
  EXPECT_EQ(resumed->step(), cut);
  ASSERT_TRUE(resumed->Advance(resumed->total_steps(), nullptr));
  ExpectSameState(whole, *resumed);
  std::filesystem::remove(path);
}

TEST(TransportRunTest, RestartIsBitIdentical) {
  auto whole = TransportRun::Create(Tiny());
  ASSERT_TRUE(whole) << whole.error().message;
  ASSERT_TRUE(whole->Advance(whole->total_steps(), nullptr));
  // Stop inside the averaging window, checkpoint, reload, finish.
  ExpectResumedRunIsTheSame(Tiny(), *whole, 1234, "splash_restart_test.bin");
  // Grains in flight: M_moving L_x / m_mean, and the transport-load law's expectation.
  auto s = whole->Summarise();
  ASSERT_TRUE(s) << s.error().message;
  double mass = 0;
  int n = 0;
  for (size_t i = 0; i < whole->system().particles().size(); ++i) {
    if (!whole->system().particles()[i].fixed) mass += whole->system().mass(i), ++n;
  }
  const double L = whole->options().length_x;
  EXPECT_NEAR(s->n_fly, s->M_moving * L / (mass / n), 1e-12 * (1 + s->n_fly));
  EXPECT_NEAR(s->n_fly_expected, (s->theta - s->theta_t) / 0.63 * L / (mass / n), 1e-12);
  EXPECT_GT(s->n_fly_expected, 0.0);
}

TEST(TransportRunTest, TheSameStateWritesTheSameCheckpointBytes) {
  // Two runs of the same case write byte-identical checkpoints (no uninitialised padding), so a
  // user can compare checkpoint files with cmp.
  std::string bytes[2];
  for (int k = 0; k < 2; ++k) {
    std::vector<char> churn(1000 + 777 * k, static_cast<char>(0x5a + k));  // a different heap
    auto run = TransportRun::Create(Tiny());
    ASSERT_TRUE(run) << run.error().message;
    ASSERT_TRUE(run->Advance(500, nullptr));
    const auto path = std::filesystem::temp_directory_path() / "splash_bytes_test.bin";
    ASSERT_TRUE(run->WriteCheckpoint(path));
    std::ifstream in(path, std::ios::binary);
    bytes[k].assign(std::istreambuf_iterator<char>(in), {});
    std::filesystem::remove(path);
  }
  ASSERT_GT(bytes[0].size(), 1000u);
  EXPECT_TRUE(bytes[0] == bytes[1]);
}

TEST(TransportRunTest, RestartIsBitIdenticalWithTheTransientFluid) {
  TransportOptions o = Tiny();
  o.fluid_solver = "transient";
  auto whole = TransportRun::Create(o);
  ASSERT_TRUE(whole) << whole.error().message;
  ASSERT_TRUE(whole->Advance(whole->total_steps(), nullptr));
  ExpectResumedRunIsTheSame(o, *whole, 777, "splash_restart_transient.bin");
  EXPECT_NE(whole->fluid().u().back(), 0.0);
}

// Runs `o` on one and on two threads, expects the same state bit for bit; returns the first.
std::optional<TransportRun> RunOnOneAndTwoThreads(TransportOptions o) {
  o.threads = 1;
  auto a = TransportRun::Create(o);
  o.threads = 2;
  auto b = TransportRun::Create(o);
  EXPECT_TRUE(a && b);
  if (!a || !b) return std::nullopt;
  EXPECT_TRUE(a->Advance(a->total_steps(), nullptr));
  EXPECT_TRUE(b->Advance(b->total_steps(), nullptr));
  ExpectSameState(*a, *b);
  return std::move(*a);
}

TEST(TransportRunTest, DeterministicAndIndependentOfTheThreadCount) {
  EXPECT_TRUE(RunOnOneAndTwoThreads(Tiny()));
}

TEST(TransportRunTest, ParallelContactTermsGiveTheOneThreadSums) {
  // Enough contacts per step for two threads to split the energy-balance and plane sums by
  // height: every sum must be the one-thread sum, bit for bit.
  TransportOptions o = SmallBedload();
  o.length_x = 48;
  o.spinup_time = 5;
  o.averaging_time = 3;
  const auto a = RunOnOneAndTwoThreads(o);
  ASSERT_TRUE(a);
  const auto& p = a->system().particles();
  size_t touching = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    for (size_t j = i + 1; j < p.size(); ++j) {
      if (p[i].fixed && p[j].fixed) continue;
      double dx = std::fabs(p[i].x - p[j].x);
      dx = std::min(dx, o.length_x - dx);
      touching += std::hypot(dx, p[i].z - p[j].z) < 0.5 * (p[i].d + p[j].d);
    }
  }
  EXPECT_GT(touching, 2 * TransportRun::kContactsPerThread) << "the parallel split was not used";
}

// output.contact_every samples the contact terms of the averages every k-th step: the
// trajectory is the same bit for bit (sampling only observes), a resumed run is the same bit
// for bit as an uninterrupted one (cut between two sampled steps), and the sampled averages of
// the planes' contact stress and of the collisional dissipation equal the every-step ones to
// their sampling error (contacts last t_c = 20-28 steps, so three-step samples carry nearly
// all of their information).
TEST(TransportRunTest, SampledContactTermsObserveTheSameRunAndResume) {
  TransportOptions every = Tiny(), sampled = Tiny();
  sampled.contact_every = 3;
  auto a = TransportRun::Create(every);
  auto b = TransportRun::Create(sampled);
  ASSERT_TRUE(a && b);
  ASSERT_TRUE(a->Advance(a->total_steps(), nullptr));
  ASSERT_TRUE(b->Advance(b->total_steps(), nullptr));
  const auto& pa = a->system().particles();
  const auto& pb = b->system().particles();
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pa[i].x, pb[i].x) << i;
    EXPECT_EQ(pa[i].vz, pb[i].vz) << i;
  }
  EXPECT_EQ(a->series().Q, b->series().Q);
  // Sampled against every-step averages: the planes' contact P_zz summed over the planes, and
  // the collisional dissipation Gamma^coll_zz summed over the profile.
  auto sum = [](const std::vector<double>& v) {
    double t = 0;
    for (double x : v) t += x;
    return t;
  };
  const double pa_c = sum(a->planes().contact(1)), pb_c = sum(b->planes().contact(1));
  const auto ea = a->energy().Compute(1.0 / 2, a->exclusion_top()),
             eb = b->energy().Compute(1.0 / 2, b->exclusion_top());
  const double ga = sum(ea.gamma_coll_zz), gb = sum(eb.gamma_coll_zz);
  std::printf("contact P_zz sum %.6g / %.6g, Gamma^coll_zz sum %.6g / %.6g (every / 3rd step)\n",
              pa_c, pb_c, ga, gb);
  EXPECT_NEAR(pb_c / pa_c, 1.0, 0.005);
  EXPECT_NEAR(gb / ga, 1.0, 0.02);
  // Resume between two sampled steps.
  ExpectResumedRunIsTheSame(sampled, *b, 1235, "splash_restart_sampled.bin");
}

TEST(TransportRunTest, CorruptedCheckpointIsDetectedNotLoaded) {
  auto run = TransportRun::Create(Tiny());
  ASSERT_TRUE(run);
  ASSERT_TRUE(run->Advance(2000, nullptr));
  const auto path = std::filesystem::temp_directory_path() / "splash_corrupt_test.bin";
  ASSERT_TRUE(run->WriteCheckpoint(path));
  const auto size = std::filesystem::file_size(path);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 2));
    char c = 0;
    f.read(&c, 1);
    f.seekp(static_cast<std::streamoff>(size / 2));
    c = static_cast<char>(c ^ 0x10);
    f.write(&c, 1);
  }
  auto bad = TransportRun::LoadCheckpoint(path);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, core::ErrorCode::kData);
  EXPECT_NE(bad.error().message.find("checksum"), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find(path.string()), std::string::npos);
  std::filesystem::resize_file(path, size - 100);
  bad = TransportRun::LoadCheckpoint(path);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("truncated"), std::string::npos) << bad.error().message;
  std::filesystem::remove(path);
}

// The automatic snapshot interval: 20 over the averaging window, but not more than ~100 over the
// flowing run when the averaging window is short after a long spin-up.
TEST(TransportRunTest, AutomaticSnapshotIntervalIsBounded) {
  TransportOptions o = SmallBedload();
  o.spinup_time = 100;
  o.averaging_time = 400;
  EXPECT_DOUBLE_EQ(o.Resolved().snapshot_interval, 20);
  o.spinup_time = 1990;
  o.averaging_time = 10;
  EXPECT_DOUBLE_EQ(o.Resolved().snapshot_interval, 20);
  o.snapshot_interval = 0.5;  // an explicit value stands
  EXPECT_DOUBLE_EQ(o.Resolved().snapshot_interval, 0.5);
}

TEST(TransportRunTest, ImpossibleParametersNameTheField) {
  struct Case {
    void (*spoil)(TransportOptions&);
    const char* field;
  };
  const Case cases[] = {
      {[](TransportOptions& o) { o.s = 1.0; }, "flow.s"},
      {[](TransportOptions& o) { o.theta = -0.1; }, "flow.theta"},
      {[](TransportOptions& o) { o.theta_ratio = 0; }, "flow.theta_ratio"},
      {[](TransportOptions& o) { o.length_x = 2; }, "domain.length_x"},
      {[](TransportOptions& o) { o.dt = 0.01; }, "time.dt"},   // t_c,min/5 is ~0.004 at s = 2
      {[](TransportOptions& o) { o.s = 3; }, "flow.theta_t"},  // no reference threshold
      {[](TransportOptions& o) { o.tangential = "spring"; }, "contact.tangential"},
      {[](TransportOptions& o) { o.contact_every = 0; }, "output.contact_every"},
      {[](TransportOptions& o) { o.neighbour_skin = -0.1; }, "contact.neighbour_skin"},
      {[](TransportOptions& o) {
         o.neighbour_skin = 0;
         o.neighbour_horizon = 1e3;
       },
       "contact.neighbour_horizon"},
      {[](TransportOptions& o) { o.nu_t_ratio = -1; }, "contact.nu_t_ratio"},
      {[](TransportOptions& o) { o.restitution = 1.0; }, "contact.restitution"},
      {[](TransportOptions& o) { o.drag_law = "stokes"; }, "drag.law"},
  };
  for (const Case& c : cases) {
    TransportOptions o = SmallBedload();
    c.spoil(o);
    auto st = o.Validate();
    ASSERT_FALSE(st) << c.field;
    EXPECT_EQ(st.error().code, core::ErrorCode::kInvalidArgument);
    EXPECT_NE(st.error().message.find(c.field), std::string::npos) << st.error().message;
  }
}

// The open-choice options reach the contact and drag laws the run uses.
TEST(TransportRunTest, OptionsSetTheContactAndDragLaws) {
  TransportOptions o = SmallBedload();
  const ContactOptions c0 = o.Contact();
  EXPECT_EQ(c0.nu_t, c0.nu_n);  // default nu_t = nu_n, the cited constants (damping_alpha 0)
  EXPECT_EQ(c0.damping_alpha, 0.0);
  EXPECT_EQ(c0.tangential, TangentialLaw::kRegularisedCoulomb);
  o.nu_t_ratio = 0.25;
  o.tangential = "cundall-strack";
  o.restitution = 0.9;
  o.mu = 0.4;
  const ContactOptions c = o.Contact();
  EXPECT_DOUBLE_EQ(c.nu_t, 0.25 * c.nu_n);
  EXPECT_EQ(c.tangential, TangentialLaw::kCundallStrack);
  EXPECT_EQ(c.mu, 0.4);
  // One e for every pair: small-small, mean-mean and grain-on-glued-row pairs alike.
  for (double m_eff : {SphereMass(0.8) / 2, SphereMass(1.0) / 2, SphereMass(1.2)}) {
    EXPECT_NEAR(c.LinearRestitution(m_eff), 0.9, 1e-12) << m_eff;
  }
  EXPECT_EQ(o.Drag().law, DragLaw::kSphere);
  o.drag_law = "natural";
  EXPECT_EQ(o.Drag().law, DragLaw::kNatural);
  // A run with all of them set runs, and resumes bit for bit with them (checkpoint format 3).
  TransportOptions t = Tiny();
  t.tangential = "cundall-strack";
  t.nu_t_ratio = 0.5;
  t.restitution = 0.85;
  t.drag_law = "natural";
  auto whole = TransportRun::Create(t);
  ASSERT_TRUE(whole) << whole.error().message;
  EXPECT_EQ(whole->system().options().drag_law.law, DragLaw::kNatural);
  EXPECT_GT(whole->system().options().contact.damping_alpha, 0.0);
  ASSERT_TRUE(whole->Advance(whole->total_steps(), nullptr));
  ExpectResumedRunIsTheSame(t, *whole, 1234, "splash_options_restart_test.bin");
  auto other = TransportRun::Create(Tiny());
  ASSERT_TRUE(other);
  ASSERT_TRUE(other->Advance(other->total_steps(), nullptr));
  EXPECT_NE(whole->series().Q, other->series().Q);  // the options changed the run
}

TEST(TransportRunTest, SubThresholdBedStaysAtRestInTheRunDriver) {
  TransportOptions o = Tiny();
  o.theta_ratio = 0.5;
  o.spinup_time = 20;
  auto run = TransportRun::Create(o);
  ASSERT_TRUE(run);
  ASSERT_TRUE(run->Advance(run->total_steps(), nullptr));
  auto s = run->Summarise();
  ASSERT_TRUE(s) << s.error().message;
  // M counts the centres above the half-solid-fraction surface, so a static bed has M > 0: test
  // the motion instead. Q at 2 Theta_t is ~0.15 (test above).
  EXPECT_LT(std::fabs(s->Q), 1e-3);
  EXPECT_LT(run->series().kinetic_energy.back(), 1e-4);
  EXPECT_FALSE(s->sustained);
}

}  // namespace
}  // namespace splash::sim

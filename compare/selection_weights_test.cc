#include "compare/selection_weights.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "compare/gamma_estimator.h"
#include "compare/synthetic_samples.h"

namespace splash::compare {
namespace {

// A selection of known form, inside the model's family: p = 1 / (1 + exp(-(0.4 - 2.2 t + 1.2 f)))
// with t = vz / 2 and f the scaled log flux (fluxes log-uniform in [1, 100]): rising fast grains
// are found far less often than falling ones, bright ones more often.
constexpr double kVzMax = 2, kFluxLo = 1, kFluxHi = 100;
double TrueP(double vz, double flux) {
  const double t = vz / kVzMax;
  const double f = 2 * (std::log(flux) - std::log(kFluxLo)) / std::log(kFluxHi / kFluxLo) - 1;
  return 1 / (1 + std::exp(-(0.4 - 2.2 * t + 1.2 * f)));
}

// The injection of that selection: n grain-frames uniform in the box, each found with p.
core::Table Injected(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  core::Table t;
  auto& zd = t.AddColumn("z_over_d", "1").values;
  auto& vx = t.AddColumn("vx", "m/s").values;
  auto& vz = t.AddColumn("vz", "m/s").values;
  auto& flux = t.AddColumn("flux", "counts").values;
  auto& found = t.AddColumn("found", "1", true).values;
  auto& measured = t.AddColumn("measured_flux", "counts").values;
  for (int i = 0; i < n; ++i) {
    zd.push_back(8.5 + 9 * u(rng));
    vx.push_back(u(rng));
    vz.push_back(kVzMax * (2 * u(rng) - 1));
    flux.push_back(kFluxLo * std::pow(kFluxHi / kFluxLo, u(rng)));
    found.push_back(u(rng) < TrueP(vz.back(), flux.back()) ? 1 : 0);
    measured.push_back(found.back() > 0 ? flux.back() : NAN);
  }
  return t;
}

TEST(SelectionWeightsTest, LogisticModelRecoversAKnownSelection) {
  auto m = BuildSelectionModel(Injected(40000, 3), 8, 18, kVzMax, 0, 1, kFluxLo, kFluxHi, {});
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->injected_in_window, 40000);
  EXPECT_NEAR(m->FluxScale(0.5), 1.0, 1e-12);  // measured = true flux here
  double worst = 0;
  for (double vz : {-1.9, -1.0, 0.0, 1.0, 1.9}) {
    for (double flux : {1.5, 10.0, 90.0}) {
      double phi[SelectionModel::kTerms];
      m->Terms(0.5, vz, flux, phi);
      worst = std::max(worst, std::fabs(m->Probability(phi) - TrueP(vz, flux)));
    }
  }
  EXPECT_LT(worst, 0.03);
  // Too few injected grain-frames: a clear error.
  auto few = BuildSelectionModel(Injected(50, 3), 8, 18, kVzMax, 0, 1, kFluxLo, kFluxHi, {});
  ASSERT_FALSE(few);
  EXPECT_NE(few.error().message.find("too few"), std::string::npos);
}

// Samples with exactly known content, thinned by the known selection: the unweighted gamma of
// the selected samples is far from the gamma of all of them, the weighted one recovers it.
TEST(SelectionWeightsTest, WeightedGammaUndoesAKnownSelection) {
  SyntheticSamplesOptions so;
  so.tracks = 15000;
  so.frames = 20000;
  so.mu = -0.1;
  auto all = GenerateSyntheticSamples(so);
  ASSERT_TRUE(all) << all.error().message;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  core::SamplesFile sel;
  sel.calibration = all->calibration;
  const core::Table& t = all->table;
  std::vector<size_t> keep;
  std::vector<double> flux_all;
  for (size_t i = 0; i < t.num_rows(); ++i) {
    const double flux = kFluxLo * std::pow(kFluxHi / kFluxLo, u(rng));
    flux_all.push_back(flux);
    if (u(rng) < TrueP(t.Get("vz").values[i], flux)) keep.push_back(i);
  }
  for (const core::Column& c : t.columns()) {
    auto& v = sel.table.AddColumn(c.name, c.unit, c.integer).values;
    for (size_t i : keep) v.push_back(c.values[i]);
  }
  auto& flux = sel.table.AddColumn("flux", "counts").values;
  for (size_t i : keep) flux.push_back(flux_all[i]);
  GammaOptions go;
  go.resamples = 1999;
  auto truth = EstimateGamma(*all, go);
  auto plain = EstimateGamma(sel, go);
  ASSERT_TRUE(truth && plain);
  // (The selection does not depend on vx: the synthetic samples' vx is clamped to the box.)
  auto m = BuildSelectionModel(Injected(40000, 5), 8, 18, kVzMax, 0, 1, kFluxLo, kFluxHi, {});
  ASSERT_TRUE(m);
  auto w = EstimateWeightedGamma(sel, *m, go);
  ASSERT_TRUE(w) << w.error().message;
  std::printf("gamma all %.4f, selected %.4f, weighted %.4f [%.4f, %.4f] (injection sd %.4f)\n",
              truth->gamma, plain->gamma, w->result.gamma, w->result.time_block_t.lo,
              w->result.time_block_t.hi, w->injection_sd);
  EXPECT_GT(std::fabs(plain->gamma / truth->gamma - 1), 0.15);
  EXPECT_LT(std::fabs(w->result.gamma / truth->gamma - 1), 0.03);
  EXPECT_TRUE(w->result.time_block_t.Contains(truth->gamma));
  EXPECT_GT(w->injection_sd, 0);
  EXPECT_LE(w->result.time_block_t.lo, w->time_block_fixed.lo);
  EXPECT_GE(w->result.time_block_t.hi, w->time_block_fixed.hi);
  // Without a flux column: a clear error.
  core::SamplesFile no_flux = sel;
  no_flux.table = core::Table();
  for (const core::Column& c : sel.table.columns()) {
    if (c.name != "flux") no_flux.table.AddColumn(c.name, c.unit, c.values, c.integer);
  }
  auto bad = EstimateWeightedGamma(no_flux, *m, go);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("flux"), std::string::npos);
}

}  // namespace
}  // namespace splash::compare

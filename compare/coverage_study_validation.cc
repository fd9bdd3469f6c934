// Validation (ctest label `validation`): coverage of the nominal 95 % intervals of gamma on
// synthetic correlated data with exactly known gamma. The default method (time-block
// bootstrap-t) must cover 93-97 % in every cell with at least 30 time blocks.
#include <gtest/gtest.h>

#include <cstdio>

#include "compare/coverage_study.h"

namespace splash::compare {
namespace {

TEST(CoverageStudy, TimeBlockBootstrapTCoversNominally) {
  CoverageOptions o;  // 9 cells + 4 stress cells, 400 replications, B = 9999
  auto rows = RunCoverageStudy(o);
  std::printf("%s", CoverageMarkdown(rows).c_str());
  int checked = 0;
  for (const CoverageRow& r : rows) {
    EXPECT_GE(r.replications, 400);
    if (r.stress) {
      // Stress cells are reported; they must not collapse to the iid interval's failure.
      EXPECT_GE(r.cover_time_block_t, 0.85) << r.scenario << " tracks=" << r.tracks;
      continue;
    }
    if (r.mean_blocks < 30) continue;
    ++checked;
    EXPECT_GE(r.cover_time_block_t, 0.93) << r.scenario << " tracks=" << r.tracks;
    EXPECT_LE(r.cover_time_block_t, 0.97) << r.scenario << " tracks=" << r.tracks;
  }
  EXPECT_GE(checked, 6);
}

}  // namespace
}  // namespace splash::compare

#include "core/progress.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <tuple>
#include <vector>

namespace splash::core {
namespace {

std::string Capture(int force_tty, int steps) {
  std::FILE* f = std::tmpfile();
  {
    ProgressReporter::Options o;
    o.label = "work";
    o.stream = f;
    o.force_tty = force_tty;
    o.log_every_percent = 10;
    ProgressReporter p(steps, o);
    for (int i = 0; i < steps; ++i) p.Add();
  }
  std::rewind(f);
  std::string out;
  char buf[512];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  std::fclose(f);
  return out;
}

TEST(ProgressTest, NonTtyPrintsLinesNotCarriageReturns) {
  std::string out = Capture(/*force_tty=*/0, 100);
  EXPECT_EQ(out.find('\r'), std::string::npos);
  long lines = std::count(out.begin(), out.end(), '\n');
  EXPECT_GE(lines, 9);   // every 10 %
  EXPECT_LE(lines, 11);  // not every step
  EXPECT_NE(out.find("work: 100% (100/100)"), std::string::npos) << out;
}

TEST(ProgressTest, DetectsThatAFileIsNotATty) {
  std::FILE* f = std::tmpfile();
  ProgressReporter::Options o;
  o.stream = f;
  o.enabled = false;
  ProgressReporter p(10, o);
  EXPECT_FALSE(p.is_tty());
  std::fclose(f);
}

TEST(ProgressTest, TtyRedrawsWithCarriageReturn) {
  std::string out = Capture(/*force_tty=*/1, 5);
  EXPECT_NE(out.find('\r'), std::string::npos);
  EXPECT_NE(out.find("ETA"), std::string::npos);
}

TEST(ProgressTest, NonTtyAlsoPrintsWhenTimePassesWithoutProgress) {
  std::FILE* f = std::tmpfile();
  {
    ProgressReporter::Options o;
    o.label = "slow";
    o.stream = f;
    o.force_tty = 0;
    o.log_every_percent = 50;
    o.log_every_seconds = 0;  // every Add prints: time has always passed
    ProgressReporter p(100, o);
    for (int i = 0; i < 3; ++i) p.Add();
  }
  std::rewind(f);
  std::string out(4096, '\0');
  out.resize(std::fread(out.data(), 1, out.size(), f));
  std::fclose(f);
  EXPECT_NE(out.find("slow: 1% (1/100)"), std::string::npos) << out;
  EXPECT_NE(out.find("slow: 3% (3/100)"), std::string::npos) << out;
}

}  // namespace
}  // namespace splash::core

namespace splash::core {
namespace {

// A sink set process-wide receives the progress instead of the stream, and the final call with
// everything done; a disabled reporter calls nothing; an empty sink restores printing.
TEST(ProgressSinkTest, ReceivesTheProgressInsteadOfTheStream) {
  std::vector<std::tuple<std::string, uint64_t, uint64_t, bool>> calls;
  SetProgressSink([&](const std::string& label, uint64_t done, uint64_t total, bool final) {
    calls.emplace_back(label, done, total, final);
  });
  std::FILE* f = std::tmpfile();
  {
    ProgressReporter::Options o;
    o.label = "work";
    o.stream = f;
    ProgressReporter p(10, o);
    for (int i = 0; i < 10; ++i) p.Add();
  }
  {
    ProgressReporter::Options o;
    o.enabled = false;
    ProgressReporter quiet(5, o);
    quiet.Add(5);
  }
  SetProgressSink(nullptr);
  ASSERT_FALSE(calls.empty());
  EXPECT_EQ(calls.back(), std::make_tuple(std::string("work"), uint64_t{10}, uint64_t{10}, true));
  for (const auto& c : calls) EXPECT_EQ(std::get<0>(c), "work");  // nothing from `quiet`
  EXPECT_EQ(std::ftell(f), 0);                                    // nothing printed
  {
    ProgressReporter::Options o;
    o.stream = f;
    o.force_tty = 0;
    ProgressReporter p(2, o);
    p.Add(2);
  }
  EXPECT_GT(std::ftell(f), 0);  // printing again
  std::fclose(f);
}

}  // namespace
}  // namespace splash::core

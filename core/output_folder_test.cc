#include "core/output_folder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

namespace splash::core {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("splash_outdir_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void Touch(const fs::path& p) { std::ofstream(p) << "x"; }

TEST(OutputFolderTest, CreatesAMissingFolder) {
  auto d = TempDir("create") / "a" / "b";
  ASSERT_TRUE(PrepareOutputFolder(d, {"out.h5"}));
  EXPECT_TRUE(fs::is_directory(d));
}

TEST(OutputFolderTest, RefusesAFolderWithAnEarlierRunNamingTheFile) {
  auto d = TempDir("refuse");
  Touch(d / "profiles_run1.csv");
  Touch(d / "notes.txt");
  auto st = PrepareOutputFolder(d, {"gamma.json", "profiles_*.csv"});
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(st.error().message.find("profiles_run1.csv"), std::string::npos);
  EXPECT_NE(st.error().message.find("--overwrite"), std::string::npos);
  EXPECT_TRUE(fs::exists(d / "profiles_run1.csv"));  // nothing removed on refusal
}

TEST(OutputFolderTest, OverwriteRemovesOnlyTheWritersFiles) {
  auto d = TempDir("overwrite");
  Touch(d / "profiles_run1.csv");
  fs::create_directories(d / "frames");
  Touch(d / "frames" / "frame_000001.png");
  Touch(d / "notes.txt");
  OutputFolderOptions o;
  o.overwrite = true;
  ASSERT_TRUE(PrepareOutputFolder(d, {"profiles_*.csv", "frames"}, o));
  EXPECT_FALSE(fs::exists(d / "profiles_run1.csv"));
  EXPECT_FALSE(fs::exists(d / "frames"));
  EXPECT_TRUE(fs::exists(d / "notes.txt"));
}

TEST(OutputFolderTest, CheckRefusesWithoutTouchingAnything) {
  auto d = TempDir("check");
  Touch(d / "gamma.json");
  auto st = CheckOutputFolder(d, {"gamma.json"});
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("gamma.json"), std::string::npos);
  OutputFolderOptions o;
  o.overwrite = true;
  EXPECT_TRUE(CheckOutputFolder(d, {"gamma.json"}, o));
  EXPECT_TRUE(fs::exists(d / "gamma.json"));  // only PrepareOutputFolder removes
  EXPECT_TRUE(CheckOutputFolder(d / "missing", {"gamma.json"}));
  EXPECT_FALSE(fs::exists(d / "missing"));
}

TEST(OutputFolderTest, AFileInPlaceOfTheFolderIsRefused) {
  auto d = TempDir("file");
  Touch(d / "out");
  auto st = PrepareOutputFolder(d / "out", {"x"});
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("is a file"), std::string::npos);
}

TEST(OutputFolderTest, RemovesTemporariesOfDeadProcessesOnly) {
  auto d = TempDir("stale");
  Touch(d / ".tmp-999999999-0-track.h5");  // above any pid_max: not running
  const std::string mine = ".tmp-" + std::to_string(::getpid()) + "-0-track.h5";
  Touch(d / mine);
  Touch(d / ".tmp-notapid-track.h5");
  EXPECT_EQ(RemoveStaleTemporaries(d), 1);
  EXPECT_FALSE(fs::exists(d / ".tmp-999999999-0-track.h5"));
  EXPECT_TRUE(fs::exists(d / mine));
  EXPECT_TRUE(fs::exists(d / ".tmp-notapid-track.h5"));
}

TEST(OutputFolderTest, WildcardsDoNotMatchHiddenFiles) {
  auto d = TempDir("hidden");
  Touch(d / ".profiles_x.csv");
  EXPECT_TRUE(MatchingEntries(d, {"*.csv"}).empty());
  EXPECT_TRUE(MatchingEntries(d / "missing", {"*"}).empty());
}

}  // namespace
}  // namespace splash::core

#include "core/config_file.h"

#include <gtest/gtest.h>

namespace splash::core {
namespace {

TEST(ConfigFileTest, ReadsTypedValuesAndLeavesAbsentKeysAlone) {
  auto cf = ConfigFile::Parse("a = 1.5\nn = 3\n[group]\nname = \"x\"\nflag = true\n", "t.toml");
  ASSERT_TRUE(cf) << cf.error().message;
  double a = 0, missing = 7;
  int n = 0;
  std::string name;
  bool flag = false;
  ASSERT_TRUE(cf->Get("a", &a));
  ASSERT_TRUE(cf->Get("n", &n));
  ASSERT_TRUE(cf->Get("group.name", &name));
  ASSERT_TRUE(cf->Get("group.flag", &flag));
  ASSERT_TRUE(cf->Get("b", &missing));
  EXPECT_EQ(a, 1.5);
  EXPECT_EQ(n, 3);
  EXPECT_EQ(name, "x");
  EXPECT_TRUE(flag);
  EXPECT_EQ(missing, 7);
  EXPECT_TRUE(cf->CheckNoUnknownKeys());
}

TEST(ConfigFileTest, IntegerAcceptedAsFloat) {
  auto cf = ConfigFile::Parse("a = 2\n", "t.toml");
  double a = 0;
  ASSERT_TRUE(cf->Get("a", &a));
  EXPECT_EQ(a, 2.0);
}

TEST(ConfigFileTest, UnknownKeyNamesKeyAndLine) {
  auto cf = ConfigFile::Parse("a = 1\n\n[group]\nknown = 2\ntypo = 3\n", "cfg.toml");
  ASSERT_TRUE(cf);
  double a, known;
  ASSERT_TRUE(cf->Get("a", &a));
  ASSERT_TRUE(cf->Get("group.known", &known));
  Status st = cf->CheckNoUnknownKeys();
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kConfig);
  EXPECT_EQ(st.error().message, "cfg.toml:5: unknown key 'group.typo'");
  EXPECT_EQ(ExitCodeFor(st.error()), 2);
}

TEST(ConfigFileTest, UnknownTableIsReported) {
  auto cf = ConfigFile::Parse("[nobody]\nx = 1\n", "cfg.toml");
  Status st = cf->CheckNoUnknownKeys();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("unknown key 'nobody'"), std::string::npos);
}

TEST(ConfigFileTest, WrongTypeNamesKeyAndLine) {
  auto cf = ConfigFile::Parse("x = 1\ny = \"text\"\n", "cfg.toml");
  double y = 0;
  Status st = cf->Get("y", &y);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().message, "cfg.toml:2: key 'y' must be a number");
  int x = 0;
  auto cf2 = ConfigFile::Parse("x = 1.5\n", "c2.toml");
  EXPECT_FALSE(cf2->Get("x", &x));
}

TEST(ConfigFileTest, SyntaxErrorHasLineAndColumn) {
  auto cf = ConfigFile::Parse("a = 1\nb = = 2\n", "bad.toml");
  ASSERT_FALSE(cf);
  EXPECT_EQ(cf.error().code, ErrorCode::kConfig);
  EXPECT_EQ(cf.error().message.rfind("bad.toml:2:", 0), 0u) << cf.error().message;
}

TEST(ConfigFileTest, MissingFileIsConfigError) {
  auto cf = ConfigFile::Load("/nonexistent/x.toml");
  ASSERT_FALSE(cf);
  EXPECT_EQ(ExitCodeFor(cf.error()), 2);
}

TEST(ConfigFileTest, ArrayOfNumbers) {
  auto cf = ConfigFile::Parse("w = [8, 18.5]\nbad = [1, \"a\"]\n", "t.toml");
  std::vector<double> w, bad;
  ASSERT_TRUE(cf->Get("w", &w));
  EXPECT_EQ(w, (std::vector<double>{8, 18.5}));
  EXPECT_FALSE(cf->Get("bad", &bad));
}

}  // namespace
}  // namespace splash::core

#include "tools/option_binder.h"

#include <gtest/gtest.h>

#include <fstream>

namespace splash::tools {
namespace {

std::string WriteToml(const std::string& name, const std::string& text) {
  auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p.string();
}

TEST(OptionBinderTest, FlagOverridesFileAndFileOverridesDefault) {
  CLI::App app;
  double a = 1, b = 2;
  int n = 3;
  OptionBinder binder(&app);
  binder.Add("x.a", "--a", &a, "a");
  binder.Add("x.b", "--b", &b, "b");
  binder.Add("n", "", &n, "n");
  std::vector<std::string> args = {"--a", "10"};
  std::vector<const char*> argv = {"prog"};
  for (auto& s : args) argv.push_back(s.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
  auto path = WriteToml("binder_ok.toml", "n = 7\n[x]\na = 5.0\nb = 6.0\n");
  ASSERT_TRUE(binder.ApplyConfig(path));
  EXPECT_EQ(a, 10);  // flag wins
  EXPECT_EQ(b, 6);   // file wins over default
  EXPECT_EQ(n, 7);
  EXPECT_EQ(binder.ResolvedToml(), "n = 7\n\n[x]\na = 10.0\nb = 6.0\n");
}

TEST(OptionBinderTest, UnknownKeyFails) {
  CLI::App app;
  double a = 1;
  OptionBinder binder(&app);
  binder.Add("a", "--a", &a, "a");
  const char* argv[] = {"prog"};
  app.parse(1, argv);
  auto st = binder.ApplyConfig(WriteToml("binder_bad.toml", "a = 1\nbb = 2\n"));
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find(":2: unknown key 'bb'"), std::string::npos);
  EXPECT_EQ(core::ExitCodeFor(st.error()), 2);
}

TEST(OptionBinderTest, UnsignedFlagsRefuseANegativeValue) {
  CLI::App app;
  uint64_t seed = 1;
  OptionBinder binder(&app);
  binder.Add("seed", "--seed", &seed, "seed");
  const char* bad[] = {"prog", "--seed", "-1"};
  EXPECT_THROW(app.parse(3, bad), CLI::ValidationError);
  EXPECT_EQ(seed, 1u);
  app.clear();
  const char* good[] = {"prog", "--seed", "42"};
  app.parse(3, good);
  EXPECT_EQ(seed, 42u);
}

}  // namespace
}  // namespace splash::tools

namespace splash::tools {
namespace {

TEST(OptionBinderTest, KeysInBindingOrder) {
  CLI::App app;
  OptionBinder b(&app);
  double x = 0;
  int n = 0;
  std::string s;
  b.Add("b.x", "--x", &x, "");
  b.Add("a.n", "", &n, "");
  b.Add("s", "", &s, "");
  EXPECT_EQ(b.Keys(), (std::vector<std::string>{"b.x", "a.n", "s"}));
}

}  // namespace
}  // namespace splash::tools

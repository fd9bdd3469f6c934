#include "core/option_fields.h"

#include <gtest/gtest.h>

#include <cmath>

namespace splash::core {
namespace {

struct Opts {
  double a = 0.1, b = 1.0 / 3, c = 2, d = 1e-300, e = -1.5e20;
  int n = -3;
  int64_t big = -(int64_t{1} << 62);
  uint64_t seed = 12345678901234567ull;
  bool on = true;
  std::string name = "say \"hi\" \\ there";
};

OptionFields Bind(Opts& o) {
  OptionFields f;
  f.Add("flow.a", &o.a);
  f.Add("flow.b", &o.b);
  f.Add("time.c", &o.c);
  f.Add("time.d", &o.d);
  f.Add("flow.e", &o.e);
  f.Add("n", &o.n);
  f.Add("output.big", &o.big);
  f.Add("seed", &o.seed);
  f.Add("output.on", &o.on);
  f.Add("contact.name", &o.name);
  return f;
}

TEST(OptionFieldsTest, TomlRoundTripsEveryTypeBitForBit) {
  Opts in;
  const std::string toml = Bind(in).ToToml();
  Opts out;
  out.a = out.b = out.c = out.d = out.e = 0;
  out.n = 0;
  out.big = 0;
  out.seed = 0;
  out.on = false;
  out.name.clear();
  ASSERT_TRUE(Bind(out).FromToml(toml, "test", true)) << toml;
  EXPECT_EQ(out.a, in.a);
  EXPECT_EQ(out.b, in.b);
  EXPECT_EQ(out.c, in.c);
  EXPECT_EQ(out.d, in.d);
  EXPECT_EQ(out.e, in.e);
  EXPECT_EQ(out.n, in.n);
  EXPECT_EQ(out.big, in.big);
  EXPECT_EQ(out.seed, in.seed);
  EXPECT_EQ(out.on, in.on);
  EXPECT_EQ(out.name, in.name);
}

// Top-level keys first, then the sections in sorted order, keys in binding order; a whole
// double keeps a decimal point so that it reads back as a float.
TEST(OptionFieldsTest, DocumentLayout) {
  Opts o;
  EXPECT_EQ(Bind(o).ToToml(),
            "n = -3\nseed = 12345678901234567\n"
            "\n[contact]\nname = \"say \\\"hi\\\" \\\\ there\"\n"
            "\n[flow]\na = 0.1\nb = 0.3333333333333333\ne = -1.5e+20\n"
            "\n[output]\nbig = -4611686018427387904\non = true\n"
            "\n[time]\nc = 2.0\nd = 1e-300\n");
  EXPECT_EQ(TomlLiteral(&o.c), "2.0");
}

TEST(OptionFieldsTest, MissingUnknownAndMistypedKeysAreNamed) {
  Opts o;
  OptionFields f = Bind(o);
  auto missing = f.FromToml("n = 4\n", "ckpt", true);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kConfig);
  EXPECT_NE(missing.error().message.find("ckpt: key 'flow.a' is missing"), std::string::npos)
      << missing.error().message;
  // Without require_all an absent key leaves its field as it was.
  ASSERT_TRUE(f.FromToml("n = 4\n", "ckpt", false));
  EXPECT_EQ(o.n, 4);
  EXPECT_EQ(o.a, 0.1);
  auto unknown = f.FromToml("colour = 1\n", "ckpt", false);
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("colour"), std::string::npos);
  auto mistyped = f.FromToml("[flow]\na = \"x\"\n", "ckpt", false);
  ASSERT_FALSE(mistyped);
  EXPECT_NE(mistyped.error().message.find("flow.a"), std::string::npos) << mistyped.error().message;
}

}  // namespace
}  // namespace splash::core

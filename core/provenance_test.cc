#include "core/provenance.h"

#include <gtest/gtest.h>

#include "core/version.h"

namespace splash::core {
namespace {

TEST(ProvenanceTest, Hdf5RoundTrip) {
  Provenance p = Provenance::Current("splash gamma in.h5", "[gamma]\nz_lo = 8.0\n");
  p.seeds["time_block"] = 12345;
  p.seeds["trajectory"] = 678;
  EXPECT_EQ(p.version, Version());
  EXPECT_FALSE(p.git_revision.empty());
  auto path = std::filesystem::temp_directory_path() / "splash_prov.h5";
  {
    auto f = H5File::Create(path);
    ASSERT_TRUE(WriteProvenance(f->root(), p));
  }
  auto f = H5File::Open(path);
  auto r = ReadProvenance(f->root());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->command_line, p.command_line);
  EXPECT_EQ(r->config_toml, p.config_toml);
  EXPECT_EQ(r->git_revision, p.git_revision);
  EXPECT_EQ(r->seeds, p.seeds);
  EXPECT_EQ(r->created_utc, p.created_utc);
}

TEST(ProvenanceTest, JsonAndCsvCarryEverything) {
  Provenance p = Provenance::Current("cmd", "a = 1\nb = 2\n");
  p.seeds["s"] = 9;
  std::string j = p.ToJson();
  EXPECT_NE(j.find("\"git_revision\""), std::string::npos);
  EXPECT_NE(j.find("\"s\": 9"), std::string::npos);
  auto c = p.ToCsvComments();
  EXPECT_NE(std::find(c.begin(), c.end(), "seeds: s=9"), c.end());
  EXPECT_NE(std::find(c.begin(), c.end(), "  b = 2"), c.end());
}

}  // namespace
}  // namespace splash::core

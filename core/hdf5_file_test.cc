#include "core/hdf5_file.h"

#include <gtest/gtest.h>

#include <fstream>

namespace splash::core {
namespace {

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("splash_h5_" + name);
}

TEST(Hdf5FileTest, TableRoundTripWithUnitsAndAttributes) {
  auto path = TempPath("table.h5");
  Table t;
  t.AddColumn("particle", "1", {3, 3, 4}, true);
  t.AddColumn("vz", "m/s", {0.5, -0.25, 1e-9});
  {
    auto f = H5File::Create(path);
    ASSERT_TRUE(f) << f.error().message;
    ASSERT_TRUE(f->root().WriteTable("samples", t));
    ASSERT_TRUE(f->root().SetAttribute("answer", 42.5));
    ASSERT_TRUE(f->root().SetAttribute("name", "splash"));
    ASSERT_TRUE(f->root().WriteScalar("d", 2.3e-4, "m"));
    ASSERT_TRUE(f->Close());
  }
  auto f = H5File::Open(path);
  ASSERT_TRUE(f) << f.error().message;
  auto r = f->root().ReadTable("samples");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->Get("particle").values, t.Get("particle").values);
  EXPECT_TRUE(r->Get("particle").integer);
  EXPECT_EQ(r->Get("vz").values, t.Get("vz").values);
  EXPECT_EQ(r->Get("vz").unit, "m/s");
  EXPECT_EQ(*f->root().GetDoubleAttribute("answer"), 42.5);
  EXPECT_EQ(*f->root().GetStringAttribute("name"), "splash");
  std::string unit;
  EXPECT_EQ(*f->root().ReadScalar("d", &unit), 2.3e-4);
  EXPECT_EQ(unit, "m");
}

TEST(Hdf5FileTest, ExtendibleTableStreamsChunks) {
  auto path = TempPath("ext.h5");
  {
    auto f = H5File::Create(path);
    ASSERT_TRUE(f);
    auto et = ExtendibleTable::Create(f->root(), "rows", {{"step", "1", true}, {"e", "J", false}},
                                      /*chunk_rows=*/4);
    ASSERT_TRUE(et) << et.error().message;
    for (int batch = 0; batch < 5; ++batch) {
      std::vector<double> step, e;
      for (int i = 0; i < 3; ++i) {
        step.push_back(batch * 3 + i);
        e.push_back(0.5 * (batch * 3 + i));
      }
      ASSERT_TRUE(et->Append({step, e}));
    }
    EXPECT_EQ(et->num_rows(), 15u);
  }
  auto f = H5File::Open(path);
  auto r = f->root().ReadTable("rows");
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->num_rows(), 15u);
  for (int i = 0; i < 15; ++i) {
    EXPECT_EQ(r->Get("step").values[i], i);
    EXPECT_EQ(r->Get("e").values[i], 0.5 * i);
  }
  EXPECT_EQ(r->Get("e").unit, "J");
}

TEST(Hdf5FileTest, OpenErrorsNameTheFile) {
  auto missing = H5File::Open("/nonexistent/file.h5");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("/nonexistent/file.h5"), std::string::npos);
  auto path = TempPath("notreally.h5");
  std::ofstream(path) << "this is text";
  auto bad = H5File::Open(path);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("not an HDF5 file"), std::string::npos);
}

TEST(Hdf5FileTest, MissingObjectsAreErrorsWithPath) {
  auto path = TempPath("empty.h5");
  ASSERT_TRUE(H5File::Create(path));
  auto f = H5File::Open(path);
  auto t = f->root().ReadTable("samples");
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find(":/samples"), std::string::npos) << t.error().message;
  EXPECT_FALSE(f->root().ReadColumn("x"));
}

}  // namespace
}  // namespace splash::core

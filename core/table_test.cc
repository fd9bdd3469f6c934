#include "core/table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

namespace splash::core {
namespace {

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("splash_table_" + name);
}

TEST(TableTest, CsvRoundTripKeepsValuesUnitsAndIntegers) {
  Table t;
  t.AddColumn("frame", "frame", {0, 1, 2}, true);
  t.AddColumn("x", "px", {0.1, 1.0 / 3.0, -2.5e-7});
  t.AddColumn("mass", "counts", {1e10, NAN, 3});
  auto path = TempPath("rt.csv");
  ASSERT_TRUE(WriteCsv(t, path, {"made by a test", "second line"}));
  std::vector<std::string> comments;
  auto r = ReadCsv(path, &comments);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->num_columns(), 3u);
  EXPECT_TRUE(r->Get("frame").integer);
  EXPECT_FALSE(r->Get("x").integer);
  EXPECT_EQ(r->Get("x").unit, "px");
  EXPECT_EQ(r->Get("x").values, t.Get("x").values);  // bit-exact round trip
  EXPECT_TRUE(std::isnan(r->Get("mass").values[1]));
  EXPECT_EQ(comments, (std::vector<std::string>{"made by a test", "second line"}));
}

TEST(TableTest, BadNumberNamesFileLineAndColumn) {
  auto path = TempPath("bad.csv");
  std::ofstream(path) << "# units: a=m,b=m\na,b\n1,2\n3,oops\n";
  auto r = ReadCsv(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(path.string() + ":4: column 'b'"), std::string::npos)
      << r.error().message;
}

TEST(TableTest, WrongFieldCountIsAnError) {
  auto path = TempPath("short.csv");
  std::ofstream(path) << "a,b\n1\n";
  auto r = ReadCsv(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(":2: 1 fields, expected 2"), std::string::npos);
}

TEST(TableTest, ValidateRejectsRaggedColumns) {
  Table t;
  t.AddColumn("a", "m", {1, 2});
  t.AddColumn("b", "m", {1});
  EXPECT_FALSE(t.Validate());
  EXPECT_FALSE(WriteCsv(t, TempPath("ragged.csv")));
}

TEST(TableTest, RequireNamesMissingColumn) {
  Table t;
  auto r = t.Require("vz", "in.h5");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "in.h5: missing column 'vz'");
}

}  // namespace
}  // namespace splash::core

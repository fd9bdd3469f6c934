#include "core/memory.h"

#include <gtest/gtest.h>

#include <cmath>

namespace splash::core {
namespace {

TEST(MemoryTest, MachineMemoryIsPositive) { EXPECT_GT(MachineMemoryBytes(), 1e6); }

TEST(MemoryTest, SmallRequestsPassAndImpossibleOnesNameTheField) {
  EXPECT_TRUE(CheckMemory(1e6, "--grains"));
  auto st = CheckMemory(1e30, "--grains 1e+09");
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(st.error().message.find("--grains 1e+09"), std::string::npos);
  EXPECT_NE(st.error().message.find("GB"), std::string::npos);
  EXPECT_FALSE(CheckMemory(NAN, "x"));
  EXPECT_FALSE(CheckMemory(INFINITY, "x"));
}

}  // namespace
}  // namespace splash::core

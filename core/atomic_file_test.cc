#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace splash::core {
namespace {

std::filesystem::path TempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("splash_atomic_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(AtomicFileTest, CommitsCompleteFile) {
  auto dir = TempDir("commit");
  ASSERT_TRUE(WriteTextAtomically(dir / "out.txt", "hello"));
  EXPECT_EQ(Slurp(dir / "out.txt"), "hello");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
}

TEST(AtomicFileTest, FailingWriterLeavesNoPartialFileAndKeepsOldOne) {
  auto dir = TempDir("fail");
  ASSERT_TRUE(WriteTextAtomically(dir / "out.txt", "old"));
  Status st = WriteAtomically(dir / "out.txt", [](const std::filesystem::path& tmp) -> Status {
    std::ofstream f(tmp);
    f << "half of the new conte";
    f.close();
    return Fail(ErrorCode::kIo, "disk full midway");
  });
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().message, "disk full midway");
  EXPECT_EQ(Slurp(dir / "out.txt"), "old");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1) << "temporary left";
}

TEST(AtomicFileTest, ThrowingWriterIsConvertedAndCleanedUp) {
  auto dir = TempDir("throw");
  Status st = WriteAtomically(dir / "new.h5", [](const std::filesystem::path& tmp) -> Status {
    std::ofstream(tmp) << "partial";
    throw std::runtime_error("boom");
  });
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("new.h5"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "new.h5"));
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(AtomicFileTest, ErrorsNameTheFinalFileNotTheTemporary) {
  auto dir = TempDir("name");
  Status st = WriteAtomically(dir / "gamma.h5", [](const std::filesystem::path& tmp) -> Status {
    return Fail(ErrorCode::kIo, "{}: cannot create group", tmp.string());
  });
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().message, (dir / "gamma.h5").string() + ": cannot create group");
}

TEST(AtomicFileTest, TemporaryKeepsExtension) {
  AtomicOutput out(std::filesystem::path("/tmp/frame_0001.png"));
  EXPECT_EQ(out.temp_path().extension(), ".png");
  EXPECT_EQ(out.temp_path().parent_path(), "/tmp");
}

TEST(AtomicFileTest, ReadWholeFileReturnsTheBytesOrNamesThePath) {
  const auto p = std::filesystem::temp_directory_path() / "splash_read_whole.bin";
  const std::string bytes("a\0b\nc\r\n", 7);
  ASSERT_TRUE(WriteTextAtomically(p, bytes));
  auto r = ReadWholeFile(p);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, bytes);
  std::filesystem::remove(p);
  auto missing = ReadWholeFile(p);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kIo);
  EXPECT_NE(missing.error().message.find("splash_read_whole.bin"), std::string::npos);
}

}  // namespace
}  // namespace splash::core

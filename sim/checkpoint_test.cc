// The checkpoint reader: the framing, every field type, and a clear error (the file and the
// field or option key) when a field is missing or corrupt.
#include "sim/checkpoint.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <fstream>

#include "sim/test_cases.h"
#include "sim/transport_run.h"

namespace splash::sim {
namespace {

namespace fs = std::filesystem;

fs::path TempPath(const std::string& name) {
  return fs::temp_directory_path() / fmt::format("splash_{}_{}.bin", name, getpid());
}

std::vector<unsigned char> ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Writes `payload` framed as CheckpointWriter frames it (magic, version and header of `like`).
void WriteFramed(const fs::path& p, const std::vector<unsigned char>& like,
                 const std::vector<unsigned char>& payload) {
  std::vector<unsigned char> out(like.begin(), like.begin() + 12);  // magic + version
  const uint64_t len = payload.size(), hash = Fnv1a64(payload.data(), payload.size());
  out.insert(out.end(), reinterpret_cast<const unsigned char*>(&len),
             reinterpret_cast<const unsigned char*>(&len) + 8);
  out.insert(out.end(), reinterpret_cast<const unsigned char*>(&hash),
             reinterpret_cast<const unsigned char*>(&hash) + 8);
  out.insert(out.end(), payload.begin(), payload.end());
  std::ofstream(p, std::ios::binary)
      .write(reinterpret_cast<const char*>(out.data()), static_cast<std::streamsize>(out.size()));
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(CheckpointReaderTest, EveryFieldTypeReadsBackExactly) {
  const fs::path p = TempPath("ckpt_types");
  CheckpointWriter w;
  w.Put(0.1);
  w.Put(int64_t{-7});
  w.Put(std::string("flow.s = 2.0\n"));
  w.Put(std::vector<double>{1.0 / 3, -0.0, 1e300});
  w.Put(std::vector<int64_t>{});
  w.Put(std::vector<int64_t>{3, 1, 4});
  ASSERT_TRUE(w.WriteFile(p));
  auto r = CheckpointReader::Open(p);
  ASSERT_TRUE(r) << r.error().message;
  double d = 0;
  int64_t i = 0;
  std::string s;
  std::vector<double> v;
  std::vector<int64_t> e{9}, iv;
  ASSERT_TRUE(r->Read("d", &d));
  ASSERT_TRUE(r->Read("i", &i));
  ASSERT_TRUE(r->Read("s", &s));
  ASSERT_TRUE(r->Read("v", &v));
  ASSERT_TRUE(r->Read("e", &e));
  ASSERT_TRUE(r->Read("iv", &iv));
  EXPECT_EQ(d, 0.1);
  EXPECT_EQ(i, -7);
  EXPECT_EQ(s, "flow.s = 2.0\n");
  EXPECT_EQ(v, (std::vector<double>{1.0 / 3, -0.0, 1e300}));
  EXPECT_TRUE(std::signbit(v[1]));
  EXPECT_TRUE(e.empty());
  EXPECT_EQ(iv, (std::vector<int64_t>{3, 1, 4}));
  EXPECT_TRUE(r->at_end());
  // Past the end: kData naming the file and the field; the target is left as it was.
  double past = 42;
  auto st = r->Read("the missing field", &past);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, core::ErrorCode::kData);
  EXPECT_TRUE(Contains(st.error().message, "'the missing field'")) << st.error().message;
  EXPECT_TRUE(Contains(st.error().message, p.string())) << st.error().message;
  EXPECT_EQ(past, 42);
  fs::remove(p);
}

TEST(CheckpointReaderTest, ABadLengthIsRefusedNamingTheField) {
  const fs::path p = TempPath("ckpt_length");
  CheckpointWriter w;
  w.Put(int64_t{1000});  // an array's length with no elements behind it
  w.Put(1.0);
  ASSERT_TRUE(w.WriteFile(p));
  auto r = CheckpointReader::Open(p);
  ASSERT_TRUE(r);
  auto v = r->GetDoubles("series");
  ASSERT_FALSE(v);
  EXPECT_TRUE(Contains(v.error().message, "bad length of field 'series'")) << v.error().message;
  fs::remove(p);
}

TEST(CheckpointReaderTest, FramingErrorsAreNamed) {
  const fs::path p = TempPath("ckpt_frame");
  CheckpointWriter w;
  w.Put(std::vector<double>(100, 1.5));
  ASSERT_TRUE(w.WriteFile(p));
  const std::vector<unsigned char> good = ReadBytes(p);
  auto expect = [&](std::vector<unsigned char> bytes, const char* why) {
    std::ofstream(p, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()),
               static_cast<std::streamsize>(bytes.size()));
    auto r = CheckpointReader::Open(p);
    ASSERT_FALSE(r) << why;
    EXPECT_EQ(r.error().code, core::ErrorCode::kData);
    EXPECT_TRUE(Contains(r.error().message, why)) << r.error().message;
    EXPECT_TRUE(Contains(r.error().message, p.string()));
  };
  auto flipped = good;
  flipped[good.size() - 3] ^= 1;
  expect(flipped, "checksum mismatch");
  expect({good.begin(), good.end() - 8}, "truncated");
  expect({good.begin(), good.begin() + 10}, "shorter than its header");
  auto magic = good;
  magic[0] = 'X';
  expect(magic, "bad magic number");
  auto version = good;
  version[8] += 1;
  expect(version, "format version");
  fs::remove(p);
  EXPECT_EQ(CheckpointReader::Open(p).error().code, core::ErrorCode::kIo);
}

// The options part: TOML with every checkpointed key, read back bit for bit.
TEST(CheckpointReaderTest, OptionsRoundTripThroughTomlExactly) {
  TransportOptions o = SmallBedload();
  o.theta = 0.1 / 3;
  o.dt = 1e-5 / 7;
  o.seed_kick = -1;
  o.tangential = "cundall-strack";
  o.seed = 12345678901234ull;
  o.contact_every = 3;
  o.neighbour_skin = 0.3;  // speed only: not in the checkpoint
  const TransportOptions r = o.Resolved();
  auto back = TransportOptions::FromCheckpointToml(r.CheckpointToml(), "options");
  ASSERT_TRUE(back) << back.error().message;
  TransportOptions b = *back;
  for (TransportOptions::Field& f : b.Fields()) {
    TransportOptions copy = r;
    for (TransportOptions::Field& g : copy.Fields()) {
      if (std::string(g.key) != f.key) continue;
      if (!f.in_checkpoint) {
        EXPECT_FALSE(Contains(r.CheckpointToml(), "neighbour")) << f.key;
        continue;
      }
      EXPECT_EQ(core::TomlLiteral(f.target), core::TomlLiteral(g.target)) << f.key;
    }
  }
  EXPECT_EQ(b.theta, r.theta);
  EXPECT_EQ(b.dt, r.dt);
  EXPECT_EQ(b.seed, r.seed);
  EXPECT_EQ(b.tangential, "cundall-strack");
  EXPECT_EQ(b.CheckpointToml(), r.CheckpointToml());
}

TEST(CheckpointReaderTest, AMissingOrMistypedOptionIsNamed) {
  const std::string toml = SmallBedload().Resolved().CheckpointToml();
  auto without = [&](const std::string& line) {
    std::string t = toml;
    const size_t at = t.find(line);
    EXPECT_NE(at, std::string::npos) << line;
    return t.erase(at, t.find('\n', at) - at + 1);
  };
  auto missing = TransportOptions::FromCheckpointToml(without("bed_depth = "), "options");
  ASSERT_FALSE(missing);
  EXPECT_TRUE(Contains(missing.error().message, "'domain.bed_depth' is missing"))
      << missing.error().message;
  auto mistyped = TransportOptions::FromCheckpointToml(
      without("tangential = ") + "[contact]\ntangential = 3\n", "options");
  EXPECT_FALSE(mistyped);
  auto unknown = TransportOptions::FromCheckpointToml(toml + "colour = \"red\"\n", "options");
  ASSERT_FALSE(unknown);
  EXPECT_TRUE(Contains(unknown.error().message, "colour")) << unknown.error().message;
}

// TransportRun::LoadCheckpoint: a checkpoint whose options lack a key, or whose payload ends
// inside a part, is refused with kData naming the file and the key or the field.
TEST(CheckpointReaderTest, LoadCheckpointNamesTheMissingKeyOrField) {
  const fs::path p = TempPath("ckpt_load");
  auto run = TransportRun::Create(SmallBedload());
  ASSERT_TRUE(run) << run.error().message;
  ASSERT_TRUE(run->WriteCheckpoint(p));
  ASSERT_TRUE(TransportRun::LoadCheckpoint(p)) << "the intact checkpoint loads";
  const std::vector<unsigned char> good = ReadBytes(p);
  const std::vector<unsigned char> payload(good.begin() + 28, good.end());

  // The options' TOML without flow.s, the rest as it was.
  int64_t n = 0;
  std::memcpy(&n, payload.data(), 8);
  std::string toml(payload.begin() + 8, payload.begin() + 8 + n);
  const size_t at = toml.find("\ns = ");
  ASSERT_NE(at, std::string::npos);
  toml.erase(at + 1, toml.find('\n', at + 1) - at);
  CheckpointWriter w;
  w.Put(toml);
  std::vector<unsigned char> edited(payload.begin() + 8 + n, payload.end());
  w.PutRaw(edited.data(), edited.size());
  ASSERT_TRUE(w.WriteFile(p));
  auto bad = TransportRun::LoadCheckpoint(p);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, core::ErrorCode::kData);
  EXPECT_TRUE(Contains(bad.error().message, "corrupted checkpoint")) << bad.error().message;
  EXPECT_TRUE(Contains(bad.error().message, "'flow.s' is missing")) << bad.error().message;
  EXPECT_TRUE(Contains(bad.error().message, p.string()));

  // The payload cut inside its last part (the energy-balance block marks).
  WriteFramed(p, good, {payload.begin(), payload.end() - 4});
  bad = TransportRun::LoadCheckpoint(p);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, core::ErrorCode::kData);
  EXPECT_TRUE(Contains(bad.error().message, "checkpoint ends before field 'energy blocks'"))
      << bad.error().message;

  // Trailing bytes after the last part.
  std::vector<unsigned char> longer = payload;
  longer.push_back(0);
  WriteFramed(p, good, longer);
  bad = TransportRun::LoadCheckpoint(p);
  ASSERT_FALSE(bad);
  EXPECT_TRUE(Contains(bad.error().message, "trailing bytes")) << bad.error().message;
  fs::remove(p);
}

}  // namespace
}  // namespace splash::sim

#include "sim/checkpoint.h"

#include <cstring>
#include <fstream>

#include "core/atomic_file.h"

namespace splash::sim {
namespace {
constexpr char kMagic[8] = {'S', 'P', 'L', 'A', 'S', 'H', 'C', 'K'};
// 2: output.contact_every, the planes' contact samples; 3: contact.nu_t_ratio,
// contact.restitution, drag.law; 4: the options as TOML, the run's state part by part.
constexpr uint32_t kVersion = 4;
constexpr size_t kHeader = 8 + 4 + 8 + 8;
}  // namespace

uint64_t Fnv1a64(const unsigned char* data, size_t n) {
  uint64_t h = 14695981039346656037ull;
  for (size_t i = 0; i < n; ++i) {
    h ^= data[i];
    h *= 1099511628211ull;
  }
  return h;
}

void CheckpointWriter::PutRaw(const void* data, size_t bytes) {
  if (bytes == 0) return;
  const auto* p = static_cast<const unsigned char*>(data);
  buf_.insert(buf_.end(), p, p + bytes);
}
void CheckpointWriter::Put(const std::string& s) {
  Put(static_cast<int64_t>(s.size()));
  PutRaw(s.data(), s.size());
}
void CheckpointWriter::Put(const std::vector<double>& v) {
  Put(static_cast<int64_t>(v.size()));
  PutRaw(v.data(), v.size() * sizeof(double));
}
void CheckpointWriter::Put(const std::vector<int64_t>& v) {
  Put(static_cast<int64_t>(v.size()));
  PutRaw(v.data(), v.size() * sizeof(int64_t));
}

core::Status CheckpointWriter::WriteFile(const std::filesystem::path& path) const {
  return core::WriteAtomically(path, [&](const std::filesystem::path& tmp) -> core::Status {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) return core::Fail(core::ErrorCode::kIo, "{}: cannot open for writing", tmp.string());
    const uint64_t len = buf_.size();
    const uint64_t hash = Fnv1a64(buf_.data(), buf_.size());
    out.write(kMagic, 8);
    out.write(reinterpret_cast<const char*>(&kVersion), 4);
    out.write(reinterpret_cast<const char*>(&len), 8);
    out.write(reinterpret_cast<const char*>(&hash), 8);
    out.write(reinterpret_cast<const char*>(buf_.data()), static_cast<std::streamsize>(len));
    out.close();
    if (!out) return core::Fail(core::ErrorCode::kIo, "{}: write failed", path.string());
    return core::Ok();
  });
}

core::Result<CheckpointReader> CheckpointReader::Open(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return core::Fail(core::ErrorCode::kIo, "{}: cannot open checkpoint", path.string());
  std::vector<unsigned char> all((std::istreambuf_iterator<char>(in)),
                                 std::istreambuf_iterator<char>());
  auto corrupt = [&](const char* why) {
    return core::Fail(core::ErrorCode::kData, "{}: corrupted checkpoint ({}); not loaded",
                      path.string(), why);
  };
  if (all.size() < kHeader) return corrupt("shorter than its header");
  if (std::memcmp(all.data(), kMagic, 8) != 0) return corrupt("bad magic number");
  uint32_t version = 0;
  uint64_t len = 0, hash = 0;
  std::memcpy(&version, all.data() + 8, 4);
  std::memcpy(&len, all.data() + 12, 8);
  std::memcpy(&hash, all.data() + 20, 8);
  if (version != kVersion) {
    return core::Fail(core::ErrorCode::kData,
                      "{}: checkpoint format version {}, this splash reads version {} (written by "
                      "{} splash: resume it with that version, or start the case again); not "
                      "loaded",
                      path.string(), version, kVersion,
                      version < kVersion ? "an older" : "a newer");
  }
  if (all.size() - kHeader != len) return corrupt("truncated or padded payload");
  if (Fnv1a64(all.data() + kHeader, len) != hash) return corrupt("checksum mismatch");
  CheckpointReader r;
  r.file_ = path.string();
  r.buf_.assign(all.begin() + kHeader, all.end());
  return r;
}

core::Status CheckpointReader::GetRaw(void* out, size_t bytes, const char* field) {
  if (bytes == 0) return core::Ok();  // empty arrays have no storage (out may be null)
  if (bytes > buf_.size() - pos_) {
    return core::Fail(core::ErrorCode::kData, "{}: checkpoint ends before field '{}'", file_,
                      field);
  }
  std::memcpy(out, buf_.data() + pos_, bytes);
  pos_ += bytes;
  return core::Ok();
}
core::Result<double> CheckpointReader::GetDouble(const char* field) {
  double v = 0;
  SPLASH_RETURN_IF_ERROR(GetRaw(&v, sizeof v, field));
  return v;
}
core::Result<int64_t> CheckpointReader::GetInt(const char* field) {
  int64_t v = 0;
  SPLASH_RETURN_IF_ERROR(GetRaw(&v, sizeof v, field));
  return v;
}
core::Result<std::string> CheckpointReader::GetString(const char* field) {
  auto n = GetInt(field);
  if (!n) return tl::unexpected(n.error());
  if (*n < 0 || static_cast<uint64_t>(*n) > buf_.size() - pos_) {
    return core::Fail(core::ErrorCode::kData, "{}: bad length of field '{}'", file_, field);
  }
  std::string s(static_cast<size_t>(*n), '\0');
  SPLASH_RETURN_IF_ERROR(GetRaw(s.data(), s.size(), field));
  return s;
}
template <typename T>
core::Result<std::vector<T>> CheckpointReader::GetArray(const char* field) {
  auto n = GetInt(field);
  if (!n) return tl::unexpected(n.error());
  if (*n < 0 || static_cast<uint64_t>(*n) > (buf_.size() - pos_) / sizeof(T)) {
    return core::Fail(core::ErrorCode::kData, "{}: bad length of field '{}'", file_, field);
  }
  std::vector<T> v(static_cast<size_t>(*n));
  SPLASH_RETURN_IF_ERROR(GetRaw(v.data(), v.size() * sizeof(T), field));
  return v;
}
core::Result<std::vector<double>> CheckpointReader::GetDoubles(const char* field) {
  return GetArray<double>(field);
}
core::Result<std::vector<int64_t>> CheckpointReader::GetInts(const char* field) {
  return GetArray<int64_t>(field);
}

namespace {
template <typename T>
core::Status Assign(core::Result<T> r, T* out) {
  if (!r) return tl::unexpected(r.error());
  *out = std::move(*r);
  return core::Ok();
}
}  // namespace

core::Status CheckpointReader::Read(const char* field, double* out) {
  return Assign(GetDouble(field), out);
}
core::Status CheckpointReader::Read(const char* field, int64_t* out) {
  return Assign(GetInt(field), out);
}
core::Status CheckpointReader::Read(const char* field, std::string* out) {
  return Assign(GetString(field), out);
}
core::Status CheckpointReader::Read(const char* field, std::vector<double>* out) {
  return Assign(GetDoubles(field), out);
}
core::Status CheckpointReader::Read(const char* field, std::vector<int64_t>* out) {
  return Assign(GetInts(field), out);
}

core::Error CheckpointReader::Corrupt(const std::string& why) const {
  return {core::ErrorCode::kData,
          fmt::format("{}: corrupted checkpoint ({}); not loaded", file_, why)};
}

}  // namespace splash::sim

// Binary checkpoints of a DEM run: a byte stream of little-endian scalars and length-prefixed
// arrays, framed as  magic "SPLASHCK" | format version (u32) | payload length (u64) |
// FNV-1a 64 hash of the payload (u64) | payload.  Files are written atomically (temporary name,
// then rename), so a run killed at any moment leaves the previous complete checkpoint.
// Reading verifies magic, version, length and hash and fails with kData naming the file when any
// of them is wrong: a truncated or corrupted checkpoint is detected, never loaded.
// Not thread-safe per object.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"

namespace splash::sim {

class CheckpointWriter {
 public:
  void Put(double v) { PutRaw(&v, sizeof v); }
  void Put(int64_t v) { PutRaw(&v, sizeof v); }
  void Put(const std::string& s);
  void Put(const std::vector<double>& v);
  void Put(const std::vector<int64_t>& v);
  void PutRaw(const void* data, size_t bytes);
  // Frames the payload and writes it atomically to `path` (kIo naming the file on failure).
  core::Status WriteFile(const std::filesystem::path& path) const;

 private:
  std::vector<unsigned char> buf_;
};

class CheckpointReader {
 public:
  // Reads and verifies the file (kData/kIo naming it).
  static core::Result<CheckpointReader> Open(const std::filesystem::path& path);
  // Each getter fails (kData, naming the file and the field) past the end of the payload.
  core::Result<double> GetDouble(const char* field);
  core::Result<int64_t> GetInt(const char* field);
  core::Result<std::string> GetString(const char* field);
  core::Result<std::vector<double>> GetDoubles(const char* field);
  core::Result<std::vector<int64_t>> GetInts(const char* field);
  core::Status GetRaw(void* out, size_t bytes, const char* field);
  // The getters into an existing variable (unchanged on failure).
  core::Status Read(const char* field, double* out);
  core::Status Read(const char* field, int64_t* out);
  core::Status Read(const char* field, std::string* out);
  core::Status Read(const char* field, std::vector<double>* out);
  core::Status Read(const char* field, std::vector<int64_t>* out);
  bool at_end() const { return pos_ == buf_.size(); }
  // kData "FILE: corrupted checkpoint (why); not loaded".
  core::Error Corrupt(const std::string& why) const;

 private:
  template <typename T>
  core::Result<std::vector<T>> GetArray(const char* field);
  std::string file_;
  std::vector<unsigned char> buf_;
  size_t pos_ = 0;
};

uint64_t Fnv1a64(const unsigned char* data, size_t n);

}  // namespace splash::sim

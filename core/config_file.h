// ConfigFile: a parsed TOML configuration whose keys are claimed one by one, so that any key
// nobody claimed is reported as unknown with its line number.
//
// Keys are dotted paths ("bootstrap.resamples"). Get() leaves the output untouched when the key
// is absent, sets it when present with the right type, and fails with kConfig naming the file,
// line and key when the type is wrong. CheckNoUnknownKeys() fails on the first unclaimed key.
// Integers are accepted where a float is expected. Not thread-safe.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"

namespace splash::core {

class ConfigFile {
 public:
  ConfigFile();  // empty configuration (no file given)
  ~ConfigFile();
  ConfigFile(ConfigFile&&) noexcept;
  ConfigFile& operator=(ConfigFile&&) noexcept;

  // Parse errors are kConfig with "file:line:column: reason".
  static Result<ConfigFile> Load(const std::filesystem::path& path);
  static Result<ConfigFile> Parse(const std::string& text, const std::string& source_name);

  bool Has(const std::string& key) const;
  Status Get(const std::string& key, double* out);
  Status Get(const std::string& key, int64_t* out);
  Status Get(const std::string& key, int* out);
  Status Get(const std::string& key, uint64_t* out);
  Status Get(const std::string& key, bool* out);
  Status Get(const std::string& key, std::string* out);
  Status Get(const std::string& key, std::vector<double>* out);

  Status CheckNoUnknownKeys() const;
  const std::string& source() const { return source_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string source_;
};

}  // namespace splash::core

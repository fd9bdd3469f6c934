// A small RAII wrapper over the HDF5 C API: files, groups, attributes, column datasets with a
// `unit` attribute, and extendible chunked tables that stream rows to disk.
//
// Conventions: every dataset written through this wrapper carries a string attribute `unit`.
// A table is a group holding one 1-D dataset per column (float64, or int64 for integer columns)
// plus a string attribute `columns` listing them in order, so Python (h5py) and MATLAB (h5read)
// read columns directly. Errors are returned as core::Error naming the file and object; the HDF5
// library's own error printing is switched off. Objects are move-only and not thread-safe
// (HDF5 on Debian is built without thread safety: use one thread per file).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/table.h"

namespace splash::core {

// Owns one HDF5 identifier (hid_t is int64_t in HDF5 1.10) and closes it with the right call.
class H5Id {
 public:
  enum class Kind { kNone, kFile, kGroup, kDataset, kDataspace, kAttribute, kDatatype, kPlist };
  H5Id() = default;
  H5Id(int64_t id, Kind kind) : id_(id), kind_(kind) {}
  ~H5Id() { Reset(); }
  H5Id(H5Id&& o) noexcept : id_(o.id_), kind_(o.kind_) { o.id_ = -1; }
  H5Id& operator=(H5Id&& o) noexcept;
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  int64_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void Reset();

 private:
  int64_t id_ = -1;
  Kind kind_ = Kind::kNone;
};

class H5Group {
 public:
  H5Group(H5Id id, std::string file, std::string path)
      : id_(std::move(id)), file_(std::move(file)), path_(std::move(path)) {}
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  int64_t id() const { return id_.get(); }

  Result<H5Group> CreateGroup(const std::string& name);
  Result<H5Group> OpenGroup(const std::string& name) const;
  // Opens `name` when it exists, creates it otherwise.
  Result<H5Group> RequireGroup(const std::string& name);
  bool Has(const std::string& name) const;
  Result<std::vector<std::string>> Children() const;

  // Attributes on this group (overwritten when present).
  Status SetAttribute(const std::string& name, const std::string& value);
  Status SetAttribute(const std::string& name, const char* value) {
    return SetAttribute(name, std::string(value));
  }
  Status SetAttribute(const std::string& name, double value);
  Status SetAttribute(const std::string& name, int64_t value);
  Result<std::string> GetStringAttribute(const std::string& name) const;
  Result<double> GetDoubleAttribute(const std::string& name) const;
  bool HasAttribute(const std::string& name) const;

  // 1-D datasets with a `unit` attribute. Integer datasets are int64.
  Status WriteColumn(const std::string& name, std::span<const double> values,
                     const std::string& unit);
  Status WriteIntColumn(const std::string& name, std::span<const int64_t> values,
                        const std::string& unit);
  // A scalar stored as a 1-element dataset with a unit (calibration constants, parameters).
  Status WriteScalar(const std::string& name, double value, const std::string& unit);
  // An N-d float64 dataset in C order (row-major) with a `unit` attribute.
  Status WriteArray(const std::string& name, std::span<const double> values,
                    const std::vector<size_t>& shape, const std::string& unit);
  // 1-D integer and variable-length string array attributes (H5MD's version, boundary).
  Status SetAttribute(const std::string& name, const std::vector<int64_t>& values);
  Status SetAttribute(const std::string& name, const std::vector<std::string>& values);
  // Reads any numeric 1-D dataset as doubles; `unit` receives its unit attribute ("" if none).
  Result<std::vector<double>> ReadColumn(const std::string& name, std::string* unit = nullptr,
                                         bool* integer = nullptr) const;
  Result<double> ReadScalar(const std::string& name, std::string* unit = nullptr) const;

  // Writes `table` as a subgroup `name` (see file comment). Fails if `name` exists.
  Status WriteTable(const std::string& name, const Table& table);
  // Reads a table written by WriteTable or ExtendibleTable.
  Result<Table> ReadTable(const std::string& name) const;

 private:
  std::string Where(const std::string& name) const;
  H5Id id_;
  std::string file_;
  std::string path_;
};

class H5File {
 public:
  // Creates (truncates) a file. Prefer writing under an AtomicOutput temporary name.
  static Result<H5File> Create(const std::filesystem::path& path);
  // Opens an existing file read-only (or read-write).
  static Result<H5File> Open(const std::filesystem::path& path, bool writable = false);
  H5Group& root() { return root_; }
  const H5Group& root() const { return root_; }
  // Flushes and closes; reports failure (the destructor closes silently).
  Status Close();

 private:
  H5File(H5Id file, H5Group root) : file_(std::move(file)), root_(std::move(root)) {}
  H5Id file_;
  H5Group root_;
};

// Streams rows to a table group in chunks; memory stays bounded for arbitrarily long runs.
class ExtendibleTable {
 public:
  struct ColumnSpec {
    std::string name;
    std::string unit;
    bool integer = false;
  };
  // Creates group `name` under `parent` with one extendible chunked dataset per column.
  static Result<ExtendibleTable> Create(H5Group& parent, const std::string& name,
                                        std::vector<ColumnSpec> columns, size_t chunk_rows = 4096);
  // Appends rows; `columns[j]` holds the new values of column j (all the same length).
  Status Append(const std::vector<std::vector<double>>& columns);
  size_t num_rows() const { return rows_; }

 private:
  ExtendibleTable(H5Group group, std::vector<ColumnSpec> specs, std::vector<H5Id> datasets)
      : group_(std::move(group)), specs_(std::move(specs)), datasets_(std::move(datasets)) {}
  H5Group group_;
  std::vector<ColumnSpec> specs_;
  std::vector<H5Id> datasets_;
  size_t rows_ = 0;
};

}  // namespace splash::core

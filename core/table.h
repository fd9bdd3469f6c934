// Table: named columns of equal length, each with a unit, the interchange type between stages
// (trackpy style: every stage maps table -> table). Columns hold doubles; columns flagged
// `integer` (frame, particle) hold exact integers (|v| < 2^53) and are written as integers.
//
// CSV layout (docs/formats/csv.md): '#' comment lines first (free text, provenance), one
// "# units: name=unit,name=unit" line, then a header row of column names, then data rows.
// Value type, thread-compatible.
#pragma once

#include <cstddef>
#include <deque>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"

namespace splash::core {

struct Column {
  std::string name;
  std::string unit;  // "1" for dimensionless counts, e.g. "px", "m", "m/s", "frame"
  bool integer = false;
  std::vector<double> values;
};

class Table {
 public:
  // Adds an empty column (CHECKs that the name is new) and returns it. The reference stays
  // valid when more columns are added.
  Column& AddColumn(const std::string& name, const std::string& unit, bool integer = false);
  // Adds a column with values (CHECKs the name is new).
  Column& AddColumn(const std::string& name, const std::string& unit, std::vector<double> values,
                    bool integer = false);

  bool Has(const std::string& name) const { return Find(name) != nullptr; }
  const Column* Find(const std::string& name) const;
  Column* Find(const std::string& name);
  // CHECK-fails when the column does not exist; use Find() for optional columns.
  const Column& Get(const std::string& name) const;
  Column& Get(const std::string& name);
  // kData error naming the column (and `source`) when it is missing.
  Result<const Column*> Require(const std::string& name, const std::string& source) const;

  const std::deque<Column>& columns() const { return columns_; }
  size_t num_columns() const { return columns_.size(); }
  // Rows of the first column (all columns have the same length after Validate()).
  size_t num_rows() const { return columns_.empty() ? 0 : columns_.front().values.size(); }

  // kData error when column lengths differ or an integer column holds a non-integer.
  Status Validate() const;

 private:
  std::deque<Column> columns_;  // deque: references returned by AddColumn stay valid
};

// Writes `table` as CSV atomically. `comments` become leading "# " lines.
Status WriteCsv(const Table& table, const std::filesystem::path& path,
                const std::vector<std::string>& comments = {});

// Reads a CSV written by WriteCsv (or any CSV with a header row; units then default to "").
// Comment lines other than units are returned in `comments` when non-null. Errors name the file,
// line and column: a bad number, a row with the wrong number of fields, an empty file.
Result<Table> ReadCsv(const std::filesystem::path& path,
                      std::vector<std::string>* comments = nullptr);

}  // namespace splash::core

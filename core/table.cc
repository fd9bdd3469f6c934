#include "core/table.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/check.h"

namespace splash::core {
namespace {

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}

std::string Trim(const std::string& s) {
  size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

std::string FormatValue(double v, bool integer) {
  if (std::isnan(v)) return "nan";
  if (integer) return fmt::format("{}", static_cast<long long>(v));
  return fmt::format("{}", v);  // shortest representation that round-trips
}

}  // namespace

Column& Table::AddColumn(const std::string& name, const std::string& unit, bool integer) {
  return AddColumn(name, unit, {}, integer);
}

Column& Table::AddColumn(const std::string& name, const std::string& unit,
                         std::vector<double> values, bool integer) {
  SPLASH_CHECK(!Has(name), "duplicate column '{}'", name);
  columns_.push_back(Column{name, unit, integer, std::move(values)});
  return columns_.back();
}

const Column* Table::Find(const std::string& name) const {
  for (const Column& c : columns_) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

Column* Table::Find(const std::string& name) {
  for (Column& c : columns_) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

const Column& Table::Get(const std::string& name) const {
  const Column* c = Find(name);
  SPLASH_CHECK(c != nullptr, "no column '{}'", name);
  return *c;
}

Column& Table::Get(const std::string& name) {
  Column* c = Find(name);
  SPLASH_CHECK(c != nullptr, "no column '{}'", name);
  return *c;
}

Result<const Column*> Table::Require(const std::string& name, const std::string& source) const {
  const Column* c = Find(name);
  if (c == nullptr) return Fail(ErrorCode::kData, "{}: missing column '{}'", source, name);
  return c;
}

Status Table::Validate() const {
  for (const Column& c : columns_) {
    if (c.values.size() != num_rows()) {
      return Fail(ErrorCode::kData, "column '{}' has {} rows, column '{}' has {}", c.name,
                  c.values.size(), columns_.front().name, num_rows());
    }
    if (c.integer) {
      for (size_t i = 0; i < c.values.size(); ++i) {
        double v = c.values[i];
        if (!std::isnan(v) && (v != std::floor(v) || std::fabs(v) > 9007199254740992.0)) {
          return Fail(ErrorCode::kData, "integer column '{}' row {} holds {}", c.name, i, v);
        }
      }
    }
  }
  return Ok();
}

Status WriteCsv(const Table& table, const std::filesystem::path& path,
                const std::vector<std::string>& comments) {
  SPLASH_RETURN_IF_ERROR(table.Validate());
  std::ostringstream out;
  for (const std::string& c : comments) {
    for (const std::string& line : Split(c, '\n')) out << "# " << line << '\n';
  }
  out << "# units: ";
  for (size_t j = 0; j < table.num_columns(); ++j) {
    out << (j ? "," : "") << table.columns()[j].name << '=' << table.columns()[j].unit;
  }
  out << '\n';
  for (size_t j = 0; j < table.num_columns(); ++j) {
    out << (j ? "," : "") << table.columns()[j].name;
  }
  out << '\n';
  for (size_t i = 0; i < table.num_rows(); ++i) {
    for (size_t j = 0; j < table.num_columns(); ++j) {
      const Column& c = table.columns()[j];
      out << (j ? "," : "") << FormatValue(c.values[i], c.integer);
    }
    out << '\n';
  }
  return WriteTextAtomically(path, out.str());
}

Result<Table> ReadCsv(const std::filesystem::path& path, std::vector<std::string>* comments) {
  std::ifstream in(path);
  if (!in) return Fail(ErrorCode::kIo, "{}: cannot open for reading", path.string());
  std::string line;
  size_t line_no = 0;
  std::vector<std::string> names;
  std::vector<std::pair<std::string, std::string>> units;
  while (std::getline(in, line)) {
    ++line_no;
    std::string t = Trim(line);
    if (t.empty()) continue;
    if (t[0] == '#') {
      std::string body = Trim(t.substr(1));
      if (body.rfind("units:", 0) == 0) {
        for (const std::string& kv : Split(Trim(body.substr(6)), ',')) {
          size_t eq = kv.find('=');
          if (eq == std::string::npos) {
            return Fail(ErrorCode::kData, "{}:{}: malformed units entry '{}'", path.string(),
                        line_no, kv);
          }
          units.emplace_back(Trim(kv.substr(0, eq)), Trim(kv.substr(eq + 1)));
        }
      } else if (comments != nullptr) {
        comments->push_back(body);
      }
      continue;
    }
    for (const std::string& n : Split(t, ',')) names.push_back(Trim(n));
    break;
  }
  if (names.empty()) return Fail(ErrorCode::kData, "{}: no header row", path.string());
  Table table;
  for (const std::string& n : names) {
    if (n.empty() || table.Has(n)) {
      return Fail(ErrorCode::kData, "{}:{}: empty or duplicate column name '{}'", path.string(),
                  line_no, n);
    }
    std::string unit;
    for (const auto& [k, u] : units) {
      if (k == n) unit = u;
    }
    table.AddColumn(n, unit);
  }
  std::vector<bool> all_integer(names.size(), true);
  while (std::getline(in, line)) {
    ++line_no;
    std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::vector<std::string> fields = Split(t, ',');
    if (fields.size() != names.size()) {
      return Fail(ErrorCode::kData, "{}:{}: {} fields, expected {}", path.string(), line_no,
                  fields.size(), names.size());
    }
    for (size_t j = 0; j < fields.size(); ++j) {
      std::string f = Trim(fields[j]);
      char* end = nullptr;
      errno = 0;
      double v = std::strtod(f.c_str(), &end);
      if (f.empty() || end != f.c_str() + f.size()) {
        return Fail(ErrorCode::kData, "{}:{}: column '{}': '{}' is not a number", path.string(),
                    line_no, names[j], f);
      }
      if (f.find_first_of(".eE") != std::string::npos || std::isnan(v)) all_integer[j] = false;
      table.Get(names[j]).values.push_back(v);
    }
  }
  for (size_t j = 0; j < names.size(); ++j) {
    Column& c = table.Get(names[j]);
    c.integer = all_integer[j] && !c.values.empty();
  }
  return table;
}

}  // namespace splash::core

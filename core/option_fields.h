// OptionFields: a list of Options fields, each bound to a dotted TOML key ("flow.s"), written to
// and read from TOML text. The one serialisation of resolved options: `tools/` binds the same
// fields to flags (tools/option_binder.h), libraries write them into checkpoints and read them
// back, without tools/.
//
// ToToml() writes every field as `leaf = value` under its section ([flow]), sections in sorted
// order and fields in binding order; doubles in the shortest form that reads back to the same
// bits ("0.1", "1e-05", "2.0"), so ToToml then FromToml restores every field exactly.
// FromToml() fails (kConfig, naming the source, the line and the key) on a wrong type, an unknown
// key, or with `require_all` on a missing one; fields whose key is absent are left untouched
// otherwise. Not thread-safe per object; the targets must outlive it.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "core/error.h"

namespace splash::core {

using OptionTarget = std::variant<double*, int*, int64_t*, uint64_t*, bool*, std::string*>;

// The TOML literal of a target's current value ("\"coulomb\"", "true", "2.0", "7").
std::string TomlLiteral(const OptionTarget& target);

// `fields`, each (key, current value), as a TOML document with sections from the dotted keys.
std::string ToTomlDocument(const std::vector<std::pair<std::string, std::string>>& fields);

class OptionFields {
 public:
  struct Field {
    std::string key;
    OptionTarget target;
  };

  void Add(std::string key, OptionTarget target) { fields_.push_back({std::move(key), target}); }
  const std::vector<Field>& fields() const { return fields_; }

  std::string ToToml() const;
  Status FromToml(const std::string& text, const std::string& source_name, bool require_all) const;

 private:
  std::vector<Field> fields_;
};

}  // namespace splash::core

// Provenance: what produced an output file. Written into every file splash writes: as a
// `provenance` group of string attributes in HDF5, as an object in JSON, as '#' lines in CSV.
//
// Fields: tool and version, git revision, the full command line, the fully resolved
// configuration (TOML text), the seeds used (name=value, one per random stream), the UTC creation
// time and the host name. Value type, thread-compatible.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/hdf5_file.h"

namespace splash::core {

struct Provenance {
  std::string tool = "splash";
  std::string version;
  std::string git_revision;
  std::string command_line;
  std::string config_toml;                // resolved configuration, every option with its value
  std::map<std::string, uint64_t> seeds;  // random stream name -> seed
  std::string created_utc;                // ISO 8601
  std::string host;

  // Fills version, git revision, time and host; the caller supplies the rest.
  static Provenance Current(const std::string& command_line, const std::string& config_toml);

  std::string SeedsString() const;  // "name=value;name=value"
  std::string ToJson() const;       // a JSON object, pretty-printed
  std::vector<std::string> ToCsvComments() const;
};

// Writes `p` into group `provenance` under `parent` (creating it; attributes overwritten).
Status WriteProvenance(H5Group& parent, const Provenance& p);
// Reads what WriteProvenance wrote; kData error naming the file when absent.
Result<Provenance> ReadProvenance(const H5Group& parent);

}  // namespace splash::core

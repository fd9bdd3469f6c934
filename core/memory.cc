#include "core/memory.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

namespace splash::core {

double MachineMemoryBytes() {
  double bytes =
      static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * static_cast<double>(::sysconf(_SC_PAGESIZE));
  struct rlimit rl {};
  if (::getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
    bytes = std::min(bytes, static_cast<double>(rl.rlim_cur));
  }
  std::ifstream cg("/sys/fs/cgroup/memory.max");
  std::string v;
  if (cg >> v && v != "max") {
    try {
      bytes = std::min(bytes, std::stod(v));
    } catch (const std::exception&) {
    }
  }
  return bytes;
}

Status CheckMemory(double bytes, const std::string& what, double fraction) {
  const double have = MachineMemoryBytes();
  if (!(bytes <= fraction * have)) {  // also catches NaN and inf
    return Fail(
        ErrorCode::kInvalidArgument,
        "{} needs about {:.3g} GB of memory, more than {:.0f} % of this machine's {:.3g} GB: "
        "make it smaller (or run on a larger machine)",
        what, bytes / 1e9, 100 * fraction, have / 1e9);
  }
  return Ok();
}

}  // namespace splash::core

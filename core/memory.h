// Checks a request's memory against the machine's before anything is allocated, so that an
// impossible size gives an error naming the field instead of std::bad_alloc (or a machine that
// swaps to a halt).
//
// MachineMemoryBytes(): physical memory (sysconf), lowered to the address-space limit (RLIMIT_AS)
// and the cgroup v2 memory.max where those are set. CheckMemory() fails with kInvalidArgument
// (exit 2) when `bytes` exceeds `fraction` of it; the message names `what` (the flag or key that
// implied the size), both sizes in GB and what to do. Thread-safe.
#pragma once

#include <string>

#include "core/error.h"

namespace splash::core {

double MachineMemoryBytes();

Status CheckMemory(double bytes, const std::string& what, double fraction = 0.8);

}  // namespace splash::core

// Small transport cases shared by the sim tests (unit and validation): options only, no state.
#pragma once

#include "sim/transport_run.h"

namespace splash::sim {

// s = 2 at Theta = 2 Theta_t on a 24 d box with 5 d of bed (data_samples/dem/quick_bedload.toml):
// transport in seconds; the validation test lengthens the averaging.
inline TransportOptions SmallBedload() {
  TransportOptions o;
  o.s = 2;
  o.theta_ratio = 2;
  o.length_x = 24;
  o.bed_depth = 5;
  o.fluid_height = 60;
  o.spinup_time = 60;
  o.averaging_time = 60;
  o.profile_height = 30;
  o.seed = 7;
  o.threads = 1;  // results do not depend on it (tested); one thread shares ctest -j best
  return o;
}

}  // namespace splash::sim

// The contact law of sim/contact.h over a range of listed pairs at once, written so the compiler
// vectorises it: the DEM's inner loop (DemSystem::ComputeForces).
//
// Every pair of the range gets its force, whether it touches or not (a pair list with a skin
// holds both, in no predictable order); a separate pair gets zeros and its Cundall-Strack spring
// reset. Where the processor has AVX2 (checked at run time), four pairs are evaluated at once
// without branches; the arithmetic is ContactKernel's, operation for operation and without fused
// multiply-adds, so the results are the same bit for bit as the pair-by-pair loop over
// ContactKernel that serves the rest of the range and other processors (tested in
// contact_batch_test.cc).
//
// Units and conventions are those of sim/contact.h: r = x_i - x_j (minimum image in a periodic
// box of length L), the force on i (on j: the opposite), torques clockwise positive.
#pragma once

#include <cstdint>

#include "sim/contact.h"
#include "sim/particle.h"

namespace splash::sim {

struct ContactBatchInput {
  const Particle* particles = nullptr;
  const int32_t* pi = nullptr;   // first member of each pair
  const int32_t* pj = nullptr;   // second member
  const double* nu_n = nullptr;  // per-pair normal damping; null: options.nu_n for every pair
  Vec2* spring = nullptr;        // per-pair Cundall-Strack state (read and written; may be null
                                 // with the regularised Coulomb law)
  double length_x = 0;           // periodic length L
  double dt = 0;                 // time step (Cundall-Strack)
  ContactOptions options;
  bool reference_only = false;  // the pair-by-pair ContactKernel loop even where AVX2 is there
};

// Per-pair results, structure of arrays, each indexed by pair; a separate pair gets zeros.
struct ContactBatchOutput {
  double* fx = nullptr;  // force on i (on j: the opposite)
  double* fz = nullptr;
  double* torque_i = nullptr;
  double* torque_j = nullptr;
  double* overlap = nullptr;  // delta > 0 when the pair touches
  double* rx = nullptr;       // branch vector, written only when both rx and rz are given
  double* rz = nullptr;
};

// Pairs [k0, k1) of `in` into the same slots of `out`; returns the largest overlap (0: none).
double ContactBatch(const ContactBatchInput& in, long k0, long k1, const ContactBatchOutput& out);

}  // namespace splash::sim

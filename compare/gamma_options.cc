#include "compare/gamma_options.h"

#include <cmath>

namespace splash::compare {

core::Status GammaOptions::Validate() const {
  using core::ErrorCode;
  if (!(std::isfinite(z_lo) && std::isfinite(z_hi) && z_lo >= 0 && z_hi > z_lo)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "window: need 0 <= z_lo < z_hi (in d), got z_lo = {}, z_hi = {}", z_lo, z_hi);
  }
  if (resamples < 1999) {
    return core::Fail(ErrorCode::kInvalidArgument, "bootstrap.resamples must be >= 1999, got {}",
                      resamples);
  }
  if (threads < 0) {
    return core::Fail(ErrorCode::kInvalidArgument, "threads must be >= 0, got {}", threads);
  }
  if (block_se_lags < 0 || block_se_lags > 10) {
    return core::Fail(core::ErrorCode::kInvalidArgument,
                      "bootstrap.block_se_lags must be in 0-10 (0: no correction), got {}",
                      block_se_lags);
  }
  if (block_length < 0) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "bootstrap.block_length must be >= 0 (0: automatic), got {}", block_length);
  }
  if (!(confidence > 0.5 && confidence < 1)) {
    return core::Fail(ErrorCode::kInvalidArgument, "confidence must be in (0.5, 1), got {}",
                      confidence);
  }
  return core::Ok();
}

Weighting ParseWeighting(const std::string& s, bool* ok) {
  *ok = true;
  if (s == "number") return Weighting::kNumber;
  if (s == "mass") return Weighting::kMass;
  *ok = false;
  return Weighting::kNumber;
}

const char* WeightingName(Weighting w) { return w == Weighting::kMass ? "mass" : "number"; }

}  // namespace splash::compare

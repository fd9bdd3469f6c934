#include "sim/drag.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>

#include <cmath>
#include <memory>

namespace splash::sim {

core::Status DragOptions::Validate() const {
  if (!(c_inf > 0)) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "drag.c_inf must be > 0, got {}", c_inf);
  }
  if (!(a >= 0)) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "drag.a must be >= 0, got {}", a);
  }
  if (!(c1 > 0)) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "drag.c1 must be > 0, got {}", c1);
  }
  if (!(c2 > 0)) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "drag.c2 must be > 0, got {}", c2);
  }
  return core::Ok();
}

double DragMagnitude(double u, double d_p, double rho_f, double nu, const DragOptions& o) {
  return core::DragForceMagnitude(u, d_p, rho_f, nu, o);
}

Vec2 DragForce(Vec2 u_rel, double d_p, double rho_f, double nu, const DragOptions& o) {
  return DragCoefficients::For(d_p, rho_f, nu, o).Force(u_rel);
}

core::Result<double> SettlingVelocity(double d_p, const FlowParameters& flow,
                                      const DragOptions& o) {
  SPLASH_RETURN_IF_ERROR(flow.Validate());
  SPLASH_RETURN_IF_ERROR(o.Validate());
  struct Params {
    double d_p, weight, rho_f, nu;
    const DragOptions* o;
  } p{d_p, SphereMass(d_p) * flow.g_reduced(), flow.rho_f(), flow.nu(), &o};
  gsl_function f;
  f.function = [](double v, void* params) {
    auto* q = static_cast<Params*>(params);
    return DragMagnitude(v, q->d_p, q->rho_f, q->nu, *q->o) - q->weight;
  };
  f.params = &p;
  // Bracket: drag(0) = 0 < weight; grow the upper end until drag exceeds the weight.
  double hi = 1.0;
  while (f.function(hi, &p) < 0 && hi < 1e12) hi *= 2;
  std::unique_ptr<gsl_root_fsolver, void (*)(gsl_root_fsolver*)> solver(
      gsl_root_fsolver_alloc(gsl_root_fsolver_brent), gsl_root_fsolver_free);
  gsl_set_error_handler_off();
  gsl_root_fsolver_set(solver.get(), &f, 0.0, hi);
  for (int it = 0; it < 200; ++it) {
    gsl_root_fsolver_iterate(solver.get());
    const double lo = gsl_root_fsolver_x_lower(solver.get());
    const double up = gsl_root_fsolver_x_upper(solver.get());
    if (gsl_root_test_interval(lo, up, 0, 1e-13) == GSL_SUCCESS) {
      return gsl_root_fsolver_root(solver.get());
    }
  }
  return core::Fail(core::ErrorCode::kRuntime, "settling velocity did not converge");
}

}  // namespace splash::sim

#include "tracking/velocity_fit.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace splash::tracking {

core::Status VelocityFitOptions::Validate() const {
  if (window < 3) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "velocity.window must be >= 3, got {}",
                      window);
  }
  if (end_window < window) {
    return core::Fail(core::ErrorCode::kInvalidArgument,
                      "velocity.end_window must be >= velocity.window ({}), got {}", window,
                      end_window);
  }
  if (!(position_sigma_px >= 0)) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "velocity.position_sigma_px must be >= 0");
  }
  if (short_track_points < 0) {
    return core::Fail(core::ErrorCode::kInvalidArgument,
                      "velocity.short_track_points must be >= 0 (0: off)");
  }
  return core::Ok();
}

namespace {

// (X^T X)^-1 of a design X with kP columns. Each fit inverts its normal matrix as it always has,
// the line's by LU (the inverse of the dynamic product), the quadratic's in closed form (of the
// fixed-size 3 x 3), so that the tables stay the same to the last digit.
template <int kP>
Eigen::Matrix<double, kP, kP> InverseNormal(const Eigen::MatrixXd& X);
template <>
Eigen::Matrix2d InverseNormal<2>(const Eigen::MatrixXd& X) {
  return (X.transpose() * X).inverse();
}
template <>
Eigen::Matrix3d InverseNormal<3>(const Eigen::MatrixXd& X) {
  const Eigen::Matrix3d xtx = X.transpose() * X;
  return xtx.inverse();
}

// The least-squares fit of x and y on the same design X (rows: the points; columns: the kP
// powers of time): the coefficients, inv = (X^T X)^-1, the position sigma s (the residuals' rms
// per degree of freedom, at least `min_sigma`; 0 without degrees of freedom) and the rms
// residual per coordinate, px.
template <int kP>
struct XyFit {
  Eigen::Matrix<double, kP, kP> inv;
  Eigen::Matrix<double, kP, 1> cx, cy;
  double s = 0, rms = 0;
};

template <int kP>
XyFit<kP> SolveXy(const Eigen::MatrixXd& X, const Eigen::VectorXd& bx, const Eigen::VectorXd& by,
                  double min_sigma) {
  XyFit<kP> f;
  const int n = static_cast<int>(X.rows());
  f.inv = InverseNormal<kP>(X);
  f.cx = f.inv * (X.transpose() * bx);
  f.cy = f.inv * (X.transpose() * by);
  const double rss = (X * f.cx - bx).squaredNorm() + (X * f.cy - by).squaredNorm();
  const int dof = 2 * (n - kP);
  f.s = std::max(dof > 0 ? std::sqrt(rss / dof) : 0.0, min_sigma);
  f.rms = std::sqrt(rss / (2.0 * n));
  return f;
}

// The whole track, linear in time after the known acceleration is taken off.
std::vector<FittedPoint> FitShortTrack(const Track& track, const VelocityFitOptions& o) {
  const int n = static_cast<int>(track.points.size());
  std::vector<FittedPoint> out;
  const double t0 = track.points[0].frame;
  Eigen::MatrixXd X(n, 2);
  Eigen::VectorXd bx(n), by(n);
  for (int k = 0; k < n; ++k) {
    const TrackPoint& p = track.points[k];
    const double tau = p.frame - t0;
    X(k, 0) = 1;
    X(k, 1) = tau;
    bx(k) = p.x - 0.5 * o.known_ax_px * tau * tau;
    by(k) = p.y - 0.5 * o.known_ay_px * tau * tau;
  }
  const XyFit<2> fit = SolveXy<2>(X, bx, by, o.position_sigma_px);
  for (int k = 0; k < n; ++k) {
    const double tau = track.points[k].frame - t0;
    FittedPoint f;
    f.frame = track.points[k].frame;
    f.detection = track.points[k].detection;
    f.x = fit.cx(0) + fit.cx(1) * tau + 0.5 * o.known_ax_px * tau * tau;
    f.y = fit.cy(0) + fit.cy(1) * tau + 0.5 * o.known_ay_px * tau * tau;
    f.vx = fit.cx(1) + o.known_ax_px * tau;
    f.vy = fit.cy(1) + o.known_ay_px * tau;
    f.ax = o.known_ax_px;
    f.ay = o.known_ay_px;
    // v = c1 + a tau with a known: var(v) = s^2 inv(1, 1) at every point.
    f.sigma_vx = f.sigma_vy = fit.s * std::sqrt(fit.inv(1, 1));
    f.residual_rms = fit.rms;
    f.at_end = k == 0 || k == n - 1;
    out.push_back(f);
  }
  return out;
}

}  // namespace

std::vector<FittedPoint> FitTrack(const Track& track, const VelocityFitOptions& o) {
  const int n = static_cast<int>(track.points.size());
  if (n >= 2 && n < o.short_track_points) return FitShortTrack(track, o);
  std::vector<FittedPoint> out;
  if (n < 3) return out;
  const int wc = std::min(o.window, n);
  out.reserve(n);
  for (int i = 0; i < n; ++i) {
    int w = wc;
    int lo = i - w / 2;
    const bool shifted = lo < 0 || lo > n - w;
    if (shifted) w = std::min(o.end_window, n);
    lo = std::clamp(lo, 0, n - w);
    const double t0 = track.points[i].frame;
    Eigen::MatrixXd X(w, 3);
    Eigen::VectorXd bx(w), by(w);
    for (int k = 0; k < w; ++k) {
      const TrackPoint& p = track.points[lo + k];
      const double tau = p.frame - t0;
      X(k, 0) = 1;
      X(k, 1) = tau;
      X(k, 2) = tau * tau;
      bx(k) = p.x;
      by(k) = p.y;
    }
    const XyFit<3> fit = SolveXy<3>(X, bx, by, o.position_sigma_px);
    FittedPoint f;
    f.frame = track.points[i].frame;
    f.detection = track.points[i].detection;
    f.x = fit.cx(0);
    f.y = fit.cy(0);
    f.vx = fit.cx(1);
    f.vy = fit.cy(1);
    f.ax = 2 * fit.cx(2);
    f.ay = 2 * fit.cy(2);
    f.sigma_vx = f.sigma_vy = fit.s * std::sqrt(fit.inv(1, 1));
    f.residual_rms = fit.rms;
    f.at_end = shifted;
    out.push_back(f);
  }
  return out;
}

}  // namespace splash::tracking

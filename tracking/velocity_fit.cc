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

std::vector<FittedPoint> FitTrack(const Track& track, const VelocityFitOptions& o) {
  const int n = static_cast<int>(track.points.size());
  std::vector<FittedPoint> out;
  if (n >= 2 && n < o.short_track_points) {
    // The whole track, linear in time after the known acceleration is taken off.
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
    const Eigen::Matrix2d inv = (X.transpose() * X).inverse();
    const Eigen::Vector2d cx = inv * (X.transpose() * bx);
    const Eigen::Vector2d cy = inv * (X.transpose() * by);
    const double rss = (X * cx - bx).squaredNorm() + (X * cy - by).squaredNorm();
    const int dof = 2 * (n - 2);
    const double s = std::max(dof > 0 ? std::sqrt(rss / dof) : 0.0, o.position_sigma_px);
    const double rms = std::sqrt(rss / (2.0 * n));
    for (int k = 0; k < n; ++k) {
      const double tau = track.points[k].frame - t0;
      FittedPoint f;
      f.frame = track.points[k].frame;
      f.detection = track.points[k].detection;
      f.x = cx(0) + cx(1) * tau + 0.5 * o.known_ax_px * tau * tau;
      f.y = cy(0) + cy(1) * tau + 0.5 * o.known_ay_px * tau * tau;
      f.vx = cx(1) + o.known_ax_px * tau;
      f.vy = cy(1) + o.known_ay_px * tau;
      f.ax = o.known_ax_px;
      f.ay = o.known_ay_px;
      // var(v(tau)) = s^2 [inv00 * 0 + ...]: v = c1 + a tau, so var = s^2 inv(1, 1).
      f.sigma_vx = f.sigma_vy = s * std::sqrt(inv(1, 1));
      f.residual_rms = rms;
      f.at_end = k == 0 || k == n - 1;
      out.push_back(f);
    }
    return out;
  }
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
    const Eigen::Matrix3d xtx = X.transpose() * X;
    const Eigen::Matrix3d inv = xtx.inverse();
    const Eigen::Vector3d cx = inv * (X.transpose() * bx);
    const Eigen::Vector3d cy = inv * (X.transpose() * by);
    const double rss = (X * cx - bx).squaredNorm() + (X * cy - by).squaredNorm();
    const int dof = 2 * (w - 3);
    double s = dof > 0 ? std::sqrt(rss / dof) : 0.0;
    const double rms = std::sqrt(rss / (2.0 * w));
    s = std::max(s, o.position_sigma_px);
    FittedPoint f;
    f.frame = track.points[i].frame;
    f.detection = track.points[i].detection;
    f.x = cx(0);
    f.y = cy(0);
    f.vx = cx(1);
    f.vy = cy(1);
    f.ax = 2 * cx(2);
    f.ay = 2 * cy(2);
    f.sigma_vx = f.sigma_vy = s * std::sqrt(inv(1, 1));
    f.residual_rms = rms;
    f.at_end = shifted;
    out.push_back(f);
  }
  return out;
}

}  // namespace splash::tracking

#include "track_metrics.hpp"

#include <algorithm>
#include <cmath>

namespace axis_sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The angle from a to b in the direction of travel, in (-180, 180].
double ahead_deg(double from, double to, bool ccw) {
  double d = std::fmod((ccw ? to - from : from - to) + 540.0, 360.0) - 180.0;
  if (d == -180.0) d = 180.0;
  return d;
}

}  // namespace

CircleReport circle_report(const std::vector<double>& x, const std::vector<double>& y, double cx, double cy, double r,
                           bool ccw, double window_deg) {
  CircleReport rep;
  const std::size_t n = std::min(x.size(), y.size());
  if (n == 0) return rep;
  std::vector<double> dev(n), ang(n);
  double sum = 0.0, sum2 = 0.0, lo = 1e300, hi = -1e300;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = x[i] - cx, dy = y[i] - cy;
    dev[i] = std::hypot(dx, dy) - r;
    ang[i] = std::fmod(std::atan2(dy, dx) * 180.0 / kPi + 360.0, 360.0);
    sum += dev[i];
    sum2 += dev[i] * dev[i];
    lo = std::min(lo, dev[i]);
    hi = std::max(hi, dev[i]);
    rep.max_contour_error_m = std::max(rep.max_contour_error_m, std::fabs(dev[i]));
  }
  rep.mean_radius_deviation_m = sum / static_cast<double>(n);
  rep.rms_contour_error_m = std::sqrt(sum2 / static_cast<double>(n));
  rep.circularity_m = hi - lo;
  std::vector<double> sorted = dev;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(n / 2), sorted.end());
  rep.baseline_m = sorted[n / 2];
  for (int q = 0; q < 4; ++q) {
    Glitch& g = rep.glitches[static_cast<std::size_t>(q)];
    g.angle_deg = 90.0 * q;
    g.axis = q % 2 == 0 ? 'x' : 'y';
    // The peak inside the window, then its width: the contiguous run of samples (in time order) around it.
    std::size_t peak = n;
    for (std::size_t i = 0; i < n; ++i) {
      const double a = ahead_deg(g.angle_deg, ang[i], ccw);
      if (a < -5.0 || a > window_deg) continue;
      if (peak == n || std::fabs(dev[i] - rep.baseline_m) > std::fabs(dev[peak] - rep.baseline_m)) peak = i;
    }
    if (peak == n) continue;
    g.height_m = dev[peak] - rep.baseline_m;
    g.peak_angle_deg = ang[peak];
    const double half = 0.5 * std::fabs(g.height_m);
    const auto above = [&](std::size_t i) {
      const double a = ahead_deg(g.angle_deg, ang[i], ccw);
      return a >= -5.0 && a <= window_deg && std::fabs(dev[i] - rep.baseline_m) >= half &&
             (dev[i] - rep.baseline_m) * g.height_m > 0.0;
    };
    std::size_t a = peak, b = peak;
    while (a > 0 && above(a - 1)) --a;
    while (b + 1 < n && above(b + 1)) ++b;
    g.width_deg = std::fabs(ahead_deg(ang[a], ang[b], ccw));
    rep.max_glitch_m = std::max(rep.max_glitch_m, std::fabs(g.height_m));
  }
  return rep;
}

ContourReport contour_error(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& xr,
                            const std::vector<double>& yr, std::size_t w) {
  ContourReport rep;
  const std::size_t n = std::min(x.size(), y.size()), m = std::min(xr.size(), yr.size());
  if (n == 0 || m == 0) return rep;
  double sum2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j0 = i > w ? i - w : 0, j1 = std::min(m - 1, i + w);
    double best = 1e300;
    for (std::size_t j = j0; j <= j1; ++j) {
      const double px = x[i] - xr[j], py = y[i] - yr[j];
      if (j < j1) {  // the segment j -> j+1
        const double sx = xr[j + 1] - xr[j], sy = yr[j + 1] - yr[j], len2 = sx * sx + sy * sy;
        const double u = len2 > 0.0 ? std::clamp((px * sx + py * sy) / len2, 0.0, 1.0) : 0.0;
        best = std::min(best, std::hypot(px - u * sx, py - u * sy));
      } else {
        best = std::min(best, std::hypot(px, py));
      }
    }
    sum2 += best * best;
    rep.max_m = std::max(rep.max_m, best);
  }
  rep.rms_m = std::sqrt(sum2 / static_cast<double>(n));
  return rep;
}

}  // namespace axis_sim

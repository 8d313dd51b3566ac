#include "xy.hpp"

#include <algorithm>
#include <cmath>

namespace axisctl {

double combined_limit(double a, double b) {
  if (a <= 0.0) return b > 0.0 ? b : 0.0;
  if (b <= 0.0) return a;
  return std::min(a, b);
}

XyPlan plan_xy(double dx_m, double dy_m, double path_velocity_mps, double path_acceleration_mps2) {
  XyPlan p;
  p.path_m = std::hypot(dx_m, dy_m);
  const auto axis = [&](double d) {
    AxisMove m;
    m.distance_m = d;
    m.moves = d != 0.0;
    if (!m.moves) return m;
    const double share = std::fabs(d) / p.path_m;
    m.max_velocity_mps = path_velocity_mps > 0.0 ? path_velocity_mps * share : 0.0;
    m.max_acceleration_mps2 = path_acceleration_mps2 > 0.0 ? path_acceleration_mps2 * share : 0.0;
    return m;
  };
  p.x = axis(dx_m);
  p.y = axis(dy_m);
  return p;
}

std::uint16_t move_field(double limit, double unit) {
  if (!(limit > 0.0)) return 0;
  const double q = std::nearbyint(limit / unit);
  if (q < 1.0) return 1;
  if (q > 65535.0) return 65535;
  return static_cast<std::uint16_t>(q);
}

}  // namespace axisctl

// The coordinated XY move: one straight line, both axes starting and arriving together. Each axis gets the path's
// velocity and acceleration limits scaled by |d_axis| / |d_path|, so that its trapezoid is a scaled copy of the
// path's (same phase durations) and the tool point stays on the line. Pure, no I/O.
#pragma once

#include <cstdint>

namespace axisctl {

// A path limit from the two nodes' defaults: the smaller of the two, where 0 means unlimited.
double combined_limit(double a, double b);

struct AxisMove {
  bool moves = false;                  // false: the axis does not move (no MOVE is sent for it)
  double distance_m = 0.0;             // signed
  double max_velocity_mps = 0.0;       // 0: unlimited (the path's limit is unlimited)
  double max_acceleration_mps2 = 0.0;  // 0: unlimited
};
struct XyPlan {
  double path_m = 0.0;
  AxisMove x, y;
};

// dx_m, dy_m: the axes' displacements; path limits in m/s and m/s^2, 0 = unlimited.
XyPlan plan_xy(double dx_m, double dy_m, double path_velocity_mps, double path_acceleration_mps2);

// A limit as the MOVE frame carries it: a uint16 in `unit`s, where 0 means "the node's default". A positive limit
// never rounds to 0 (it would become the default): at least 1 unit; saturated at 65535.
std::uint16_t move_field(double limit, double unit);

}  // namespace axisctl

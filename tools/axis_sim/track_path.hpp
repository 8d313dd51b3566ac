// The paths of `axis-sim track` (docs/tracking.md): a circle, a square with rounded corners, and a CSV path, each
// sampled as position, velocity and acceleration per axis at any time (metres, m/s, m/s^2). The circle and the
// square run at a constant feed between a smooth start and stop (the feed rises and falls as a smoothstep over a
// quarter of the circle, or half a side), so that the measured part is at the feed throughout.
#pragma once

#include <string>
#include <vector>

namespace axis_sim {

struct PathSample {
  double x_m = 0.0, y_m = 0.0;
  double vx_mps = 0.0, vy_mps = 0.0;
  double ax_mps2 = 0.0, ay_mps2 = 0.0;
};

struct PathSpec {
  std::string kind = "circle";  // circle | square | csv
  double radius_m = 0.025;      // circle; the square's corner radius is corner_radius_m
  double feed_mps = 2000.0 / 60000.0;
  bool ccw = true;
  double start_angle_rad = 0.0;  // circle: where the tool starts, seen from the centre (0: on +x)
  double side_m = 0.05;          // square: side length, corners included
  double corner_radius_m = 0.005;
  std::vector<double> csv_t, csv_x, csv_y;  // csv: the rows (s, m, m), t strictly increasing, starting at 0
};

class Path {
 public:
  // Throws std::invalid_argument naming the bad field.
  explicit Path(const PathSpec& spec);
  // The reference at time t (clamped to [0, duration]); the path starts at (0, 0).
  [[nodiscard]] PathSample at(double t_s) const;
  [[nodiscard]] double duration_s() const { return duration_s_; }
  // The part a report measures (the circle's full turn at the feed); the whole path for csv.
  [[nodiscard]] double measure_from_s() const { return measure_from_s_; }
  [[nodiscard]] double measure_to_s() const { return measure_to_s_; }
  // The circle's centre (path coordinates).
  [[nodiscard]] double centre_x_m() const { return cx_; }
  [[nodiscard]] double centre_y_m() const { return cy_; }
  // The geometry at arc length s: position, unit tangent and curvature vector (circle and square).
  void geometry(double s, double p[2], double d[2], double k[2]) const;

 private:
  PathSpec spec_;
  double length_m_ = 0.0;  // circle, square: total arc length travelled
  double ramp_s_ = 0.0;    // time of each smooth ramp
  double ramp_m_ = 0.0;    // distance of each ramp
  double duration_s_ = 0.0;
  double measure_from_s_ = 0.0, measure_to_s_ = 0.0;
  double cx_ = 0.0, cy_ = 0.0;
};

// Reads t,x,y rows (a header line is skipped when it is not numeric). Returns an error message or empty.
std::string read_path_csv(const std::string& file, PathSpec& out);

}  // namespace axis_sim

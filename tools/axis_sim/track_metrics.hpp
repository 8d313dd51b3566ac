// The circular test's report (ISO 230-4 style, docs/tracking.md): the radial deviation over the angle, circularity,
// the quadrant glitch at each of the four reversals, and the contour error; and the contour error of any path.
#pragma once

#include <array>
#include <vector>

namespace axis_sim {

struct Glitch {
  double angle_deg = 0.0;  // the reversal: 0 and 180 reverse X, 90 and 270 reverse Y (angles from the centre)
  char axis = 'x';
  double height_m = 0.0;   // the largest |deviation - baseline| within the window after the reversal, signed
  double width_deg = 0.0;  // the contiguous angle around that peak where |deviation - baseline| >= height / 2
  double peak_angle_deg = 0.0;
};

struct CircleReport {
  double mean_radius_deviation_m = 0.0;  // mean of r - r_nominal
  double baseline_m = 0.0;               // the median of r - r_nominal: the servo's steady radius error
  double circularity_m = 0.0;            // max - min radius
  double rms_contour_error_m = 0.0;      // of r - r_nominal (the distance to the nominal circle)
  double max_contour_error_m = 0.0;
  std::array<Glitch, 4> glitches{};
  double max_glitch_m = 0.0;  // the largest |height|
};

// Samples of the actual tool position (x, y) around the centre (cx, cy) of a nominal circle of radius r, travelled
// counter-clockwise (ccw) or not. window_deg: how far after each reversal (in the direction of travel) the glitch
// is looked for; the window also starts 5 degrees before it.
CircleReport circle_report(const std::vector<double>& x, const std::vector<double>& y, double cx, double cy, double r,
                           bool ccw, double window_deg = 45.0);

struct ContourReport {
  double rms_m = 0.0;
  double max_m = 0.0;
};

// The distance from each actual point i to the reference polyline, searched over reference points i - w .. i + w
// (the tool lags its reference by far less than w ticks).
ContourReport contour_error(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& xr,
                            const std::vector<double>& yr, std::size_t w = 2000);

}  // namespace axis_sim

#include "track_path.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace axis_sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The arc length travelled, its rate and acceleration at t: a smoothstep ramp of ramp_s to the feed, the feed until
// ramp_s before the end, and the mirrored ramp down.
void time_law(double t, double feed, double ramp_s, double duration, double& s, double& sd, double& sdd) {
  const double ramp_m = 0.5 * feed * ramp_s;
  const double length = feed * (duration - ramp_s);  // 2 ramps of ramp_m and the constant part
  if (t <= 0.0) {
    s = sd = sdd = 0.0;
  } else if (t < ramp_s) {
    const double u = t / ramp_s;
    s = feed * ramp_s * (u * u * u - 0.5 * u * u * u * u);
    sd = feed * (3.0 * u * u - 2.0 * u * u * u);
    sdd = feed / ramp_s * (6.0 * u - 6.0 * u * u);
  } else if (t <= duration - ramp_s) {
    s = ramp_m + feed * (t - ramp_s);
    sd = feed;
    sdd = 0.0;
  } else if (t < duration) {
    const double u = (duration - t) / ramp_s;
    s = length - feed * ramp_s * (u * u * u - 0.5 * u * u * u * u);
    sd = feed * (3.0 * u * u - 2.0 * u * u * u);
    sdd = -feed / ramp_s * (6.0 * u - 6.0 * u * u);
  } else {
    s = length;
    sd = sdd = 0.0;
  }
}

}  // namespace

Path::Path(const PathSpec& spec) : spec_(spec) {
  const double f = spec.feed_mps;
  if (spec.kind == "csv") {
    const auto& t = spec.csv_t;
    if (t.size() < 2) throw std::invalid_argument("csv path: at least two rows of t,x,y");
    if (t.front() != 0.0) throw std::invalid_argument("csv path: t must start at 0");
    for (std::size_t i = 1; i < t.size(); ++i) {
      if (!(t[i] > t[i - 1])) throw std::invalid_argument("csv path: t must increase strictly");
    }
    duration_s_ = t.back();
    measure_from_s_ = 0.0;
    measure_to_s_ = duration_s_;
    return;
  }
  if (!(f > 0.0 && f <= 2.0)) throw std::invalid_argument("feed must be in (0, 120000] mm/min");
  if (spec.kind == "circle") {
    if (!(spec.radius_m >= 1e-4 && spec.radius_m <= 1.0))
      throw std::invalid_argument("radius must be in [0.1, 1000] mm");
    ramp_m_ = 0.5 * kPi * spec.radius_m;  // a quarter turn each way
    const double turn = 2.0 * kPi * spec.radius_m;
    ramp_s_ = 2.0 * ramp_m_ / f;
    duration_s_ = 2.0 * ramp_s_ + turn / f;
    measure_from_s_ = ramp_s_;
    measure_to_s_ = ramp_s_ + turn / f;
    cx_ = -spec.radius_m * std::cos(spec.start_angle_rad);
    cy_ = -spec.radius_m * std::sin(spec.start_angle_rad);
  } else if (spec.kind == "square") {
    const double a = spec.side_m, rc = spec.corner_radius_m;
    if (!(a >= 1e-3 && a <= 1.0)) throw std::invalid_argument("side must be in [1, 1000] mm");
    if (!(rc > 0.0 && 2.0 * rc < a)) throw std::invalid_argument("corner-radius must be in (0, side/2)");
    const double perimeter = 4.0 * (a - 2.0 * rc) + 2.0 * kPi * rc;
    ramp_m_ = 0.5 * a - rc;  // from the bottom side's middle to the first corner
    ramp_s_ = 2.0 * ramp_m_ / f;
    duration_s_ = 2.0 * ramp_s_ + perimeter / f;
    measure_from_s_ = ramp_s_;
    measure_to_s_ = ramp_s_ + perimeter / f;
  } else {
    throw std::invalid_argument("path must be circle, square or csv");
  }
  length_m_ = 2.0 * ramp_m_ + f * (duration_s_ - 2.0 * ramp_s_);
}

void Path::geometry(double s, double p[2], double d[2], double k[2]) const {
  const double sign = spec_.ccw ? 1.0 : -1.0;
  if (spec_.kind == "circle") {
    const double r = spec_.radius_m;
    const double phi = spec_.start_angle_rad + sign * s / r;
    p[0] = cx_ + r * std::cos(phi);
    p[1] = cy_ + r * std::sin(phi);
    d[0] = -sign * std::sin(phi);
    d[1] = sign * std::cos(phi);
    k[0] = -std::cos(phi) / r;
    k[1] = -std::sin(phi) / r;
    return;
  }
  // The square, counter-clockwise from the bottom side's middle at (0, 0); clockwise mirrors y.
  const double a = spec_.side_m, rc = spec_.corner_radius_m, straight = a - 2.0 * rc;
  const double perimeter = 4.0 * straight + 2.0 * kPi * rc;
  double rest = std::fmod(s, perimeter);
  double px = 0.0, py = 0.0, h = 0.0;
  const double pieces[9] = {0.5 * straight, 0.5 * kPi * rc, straight,       0.5 * kPi * rc, straight,
                            0.5 * kPi * rc, straight,       0.5 * kPi * rc, 0.5 * straight};
  for (int i = 0; i < 9; ++i) {
    const double len = pieces[i];
    const bool arc = i % 2 == 1;
    const double u = rest < len || i == 8 ? rest : len;
    if (!arc) {
      p[0] = px + u * std::cos(h), p[1] = py + u * std::sin(h);
      d[0] = std::cos(h), d[1] = std::sin(h);
      k[0] = k[1] = 0.0;
    } else {
      const double cxa = px - rc * std::sin(h), cya = py + rc * std::cos(h), th = h + u / rc;
      p[0] = cxa + rc * std::sin(th), p[1] = cya - rc * std::cos(th);
      d[0] = std::cos(th), d[1] = std::sin(th);
      k[0] = -std::sin(th) / rc, k[1] = std::cos(th) / rc;
    }
    if (rest < len || i == 8) break;
    rest -= len;
    px = p[0], py = p[1];
    if (arc) h += 0.5 * kPi;
  }
  p[1] *= sign, d[1] *= sign, k[1] *= sign;
}

PathSample Path::at(double t) const {
  PathSample o;
  if (spec_.kind == "csv") {  // positions only, relative to the first row (the stream derives the tangents)
    const auto& T = spec_.csv_t;
    if (t <= 0.0) return o;
    std::size_t i = 1;
    while (i + 1 < T.size() && T[i] < t) ++i;  // host side: a linear search is fine for the tool
    const double u = t >= T[i] ? 1.0 : (t - T[i - 1]) / (T[i] - T[i - 1]);
    o.x_m = spec_.csv_x[i - 1] + u * (spec_.csv_x[i] - spec_.csv_x[i - 1]) - spec_.csv_x[0];
    o.y_m = spec_.csv_y[i - 1] + u * (spec_.csv_y[i] - spec_.csv_y[i - 1]) - spec_.csv_y[0];
    return o;
  }
  double s, sd, sdd;
  time_law(t, spec_.feed_mps, ramp_s_, duration_s_, s, sd, sdd);
  double p[2], d[2], k[2];
  geometry(s, p, d, k);
  o.x_m = p[0], o.y_m = p[1];
  o.vx_mps = d[0] * sd, o.vy_mps = d[1] * sd;
  o.ax_mps2 = k[0] * sd * sd + d[0] * sdd;
  o.ay_mps2 = k[1] * sd * sd + d[1] * sdd;
  return o;
}

std::string read_path_csv(const std::string& file, PathSpec& out) {
  std::ifstream in(file);
  if (!in) return "cannot read " + file;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    for (char& c : line) {
      if (c == ',') c = ' ';
    }
    std::istringstream ss(line);
    double t, x, y;
    if (!(ss >> t >> x >> y)) {
      if (out.csv_t.empty() && n == 1) continue;  // a header
      return file + ":" + std::to_string(n) + ": expected t,x,y (s, m, m)";
    }
    if (!std::isfinite(t) || !std::isfinite(x) || !std::isfinite(y) || std::fabs(x) > 1.0 || std::fabs(y) > 1.0) {
      return file + ":" + std::to_string(n) + ": t, x, y must be finite, |x|, |y| <= 1 m";
    }
    out.csv_t.push_back(t);
    out.csv_x.push_back(x);
    out.csv_y.push_back(y);
  }
  return {};
}

}  // namespace axis_sim

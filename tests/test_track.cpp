// axis-sim track's report (tools/axis_sim/track_metrics.hpp) on synthetic contours with known glitches, its paths,
// and a short run of the two axes in process.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "track_metrics.hpp"
#include "track_path.hpp"
#include "track_run.hpp"

using namespace axis_sim;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A circle of radius r about (cx, cy), sampled at n angles from 0 (ccw or cw), with a radius error of baseline plus
// a bump of height h[q] and half-width w_deg after each reversal q (0, 90, 180, 270 degrees).
void synthetic(double r, double cx, double cy, bool ccw, double baseline, const double h[4], double w_deg,
               std::vector<double>& x, std::vector<double>& y) {
  const int n = 36000;
  for (int i = 0; i < n; ++i) {
    const double deg = (ccw ? 1.0 : -1.0) * 360.0 * i / n;
    double dr = baseline;
    for (int q = 0; q < 4; ++q) {
      double after = std::fmod((ccw ? deg - 90.0 * q : 90.0 * q - deg) + 720.0, 360.0);  // degrees past reversal q
      if (after > 180.0) after -= 360.0;
      if (after >= 0.0) dr += h[q] * std::exp(-std::pow((after - 10.0) / w_deg, 2.0));
    }
    const double a = deg * kPi / 180.0;
    x.push_back(cx + (r + dr) * std::cos(a));
    y.push_back(cy + (r + dr) * std::sin(a));
  }
}

}  // namespace

TEST_CASE("track report: glitch heights, widths and circularity of a synthetic contour", "[track]") {
  for (bool ccw : {true, false}) {
    const double h[4] = {20e-6, -8e-6, 5e-6, 12e-6};
    std::vector<double> x, y;
    synthetic(0.025, -0.025, 0.0, ccw, -3e-6, h, 4.0, x, y);
    const CircleReport rep = circle_report(x, y, -0.025, 0.0, 0.025, ccw);
    INFO("ccw " << ccw);
    CHECK(rep.baseline_m == Approx(-3e-6).margin(1e-8));
    for (int q = 0; q < 4; ++q) {
      INFO("reversal " << q);
      CHECK(rep.glitches[q].axis == (q % 2 == 0 ? 'x' : 'y'));
      CHECK(rep.glitches[q].height_m == Approx(h[q]).margin(5e-8));
      // A Gaussian exp(-(a/w)^2) is above half its peak over 2 w sqrt(ln 2) = 6.66 degrees.
      CHECK(rep.glitches[q].width_deg == Approx(2.0 * 4.0 * std::sqrt(std::log(2.0))).margin(0.05));
    }
    CHECK(rep.max_glitch_m == Approx(20e-6).margin(5e-8));
    CHECK(rep.circularity_m == Approx(28e-6).margin(1e-7));  // +20 to -8 about the baseline
    CHECK(rep.max_contour_error_m == Approx(17e-6).margin(1e-7));
  }
}

TEST_CASE("track report: a perfect circle has no glitch, an offset centre shows as circularity", "[track]") {
  const double h[4] = {0, 0, 0, 0};
  std::vector<double> x, y;
  synthetic(0.005, 0.0, 0.0, true, 0.0, h, 4.0, x, y);
  CircleReport rep = circle_report(x, y, 0.0, 0.0, 0.005, true);
  CHECK(rep.max_glitch_m < 1e-12);
  CHECK(rep.circularity_m < 1e-12);
  rep = circle_report(x, y, 2e-6, 0.0, 0.005, true);  // measured about a centre 2 um off
  CHECK(rep.circularity_m == Approx(4e-6).margin(1e-8));
}

TEST_CASE("track report: the contour error of a path is the distance to the reference polyline", "[track]") {
  std::vector<double> xr, yr, x, y;
  for (int i = 0; i < 1000; ++i) {
    xr.push_back(i * 1e-5);
    yr.push_back(0.0);
    x.push_back(std::fmax(0.0, i * 1e-5 - 3e-5));  // lagging along the path: no contour error
    y.push_back(i == 500 ? 7e-6 : 1e-6);           // 1 um beside it, 7 um at one sample
  }
  const ContourReport c = contour_error(x, y, xr, yr, 50);
  CHECK(c.max_m == Approx(7e-6).margin(1e-9));
  CHECK(c.rms_m == Approx(std::sqrt((999.0 * 1e-12 + 49e-12) / 1000.0)).epsilon(1e-6));
}

TEST_CASE("track paths: the circle starts at the origin, keeps its radius and its feed", "[track]") {
  PathSpec s;
  s.radius_m = 0.005;
  s.feed_mps = 0.05;
  s.start_angle_rad = 0.3;
  for (bool ccw : {true, false}) {
    s.ccw = ccw;
    const Path p(s);
    const PathSample a = p.at(0.0);
    CHECK(std::hypot(a.x_m, a.y_m) < 1e-12);
    for (double t = p.measure_from_s(); t < p.measure_to_s(); t += 0.01) {
      const PathSample q = p.at(t);
      CHECK(std::hypot(q.x_m - p.centre_x_m(), q.y_m - p.centre_y_m()) == Approx(0.005).epsilon(1e-9));
      CHECK(std::hypot(q.vx_mps, q.vy_mps) == Approx(0.05).epsilon(1e-9));
      CHECK(std::hypot(q.ax_mps2, q.ay_mps2) == Approx(0.05 * 0.05 / 0.005).epsilon(1e-9));  // v^2 / r
      // Direction of travel: the cross product of radius and velocity.
      const double cross = (q.x_m - p.centre_x_m()) * q.vy_mps - (q.y_m - p.centre_y_m()) * q.vx_mps;
      CHECK((cross > 0.0) == ccw);
    }
    const PathSample e = p.at(p.duration_s());
    CHECK(std::hypot(e.vx_mps, e.vy_mps) < 1e-12);  // ends at rest
  }
}

TEST_CASE("track paths: the rounded square is closed and tangent-continuous", "[track]") {
  PathSpec s;
  s.kind = "square";
  s.side_m = 0.02;
  s.corner_radius_m = 0.003;
  s.feed_mps = 0.02;
  const Path p(s);
  PathSample prev = p.at(p.measure_from_s());
  for (double t = p.measure_from_s() + 1e-4; t < p.measure_to_s(); t += 1e-4) {
    const PathSample q = p.at(t);
    CHECK(std::hypot(q.x_m - prev.x_m, q.y_m - prev.y_m) == Approx(0.02 * 1e-4).epsilon(1e-6));
    CHECK(std::fabs(q.x_m) <= 0.01 + 1e-12);
    CHECK(q.y_m >= -1e-12);
    CHECK(q.y_m <= 0.02 + 1e-12);
    prev = q;
  }
}

TEST_CASE("axis-sim track: both axes start on the same tick and follow the circle", "[track][closed-loop]") {
  TrackConfig tc;
  tc.base.compensator = "proposed-sampled";
  tc.path.radius_m = 0.002;
  tc.path.feed_mps = 2000.0 / 60000.0;
  tc.start_tick = 25;
  for (const char* numeric : {"float", "fixed"}) {
    tc.base.numeric = numeric;
    const TrackResult r = run_track(tc);
    INFO(numeric);
    CHECK(r.first_stream_tick_x == 25);
    CHECK(r.first_stream_tick_y == 25);
    CHECK(r.fault_x == 0);
    CHECK(r.fault_y == 0);
    CHECK(r.stream_x.underruns == 0);
    CHECK(r.stream_y.overruns == 0);
    // The circle is followed: far inside the 2 mm radius, and far better without a compensator than not.
    CHECK(r.circle.max_contour_error_m < 100e-6);
    CHECK(r.circle.circularity_m > 0.0);
  }
  tc.base.numeric = "float";
  tc.base.compensator = "none";
  const TrackResult none = run_track(tc);
  tc.base.compensator = "proposed-sampled";
  const TrackResult best = run_track(tc);
  CHECK(best.circle.max_glitch_m * 5.0 < none.circle.max_glitch_m);
}

TEST_CASE("axis-sim track: the feed-forward takes the lag out of the contour at high feed", "[track][closed-loop]") {
  TrackConfig tc;
  tc.base.compensator = "proposed-sampled";
  tc.path.radius_m = 0.005;
  tc.path.feed_mps = 5000.0 / 60000.0;
  const TrackResult on = run_track(tc);
  tc.feedforward = false;
  const TrackResult off = run_track(tc);
  // Without it the PD lags the circle (the radius shrinks and the RMS error grows); measured 7.6 vs 35 counts at
  // r = 25 mm (docs/tracking.md): a factor 2 is the claim tested.
  CHECK(on.circle.rms_contour_error_m * 2.0 < off.circle.rms_contour_error_m);
  CHECK(std::fabs(on.circle.mean_radius_deviation_m) < std::fabs(off.circle.mean_radius_deviation_m));
}

TEST_CASE("axis-sim track: with f_s = f_c a tight bracket takes the glitch to a few counts", "[track][closed-loop]") {
  TrackConfig tc;
  tc.base.compensator = "proposed";
  tc.base.fo_pos = tc.base.fo_neg = 10.2;
  tc.base.fu_pos = tc.base.fu_neg = 9.8;
  tc.base.coulomb_online = 0;
  tc.fs_equals_fc = true;
  tc.path.radius_m = 0.025;
  tc.path.feed_mps = 5000.0 / 60000.0;
  const TrackResult tight = run_track(tc);
  tc.base.fo_pos = tc.base.fo_neg = 19.5;
  tc.base.fu_pos = tc.base.fu_neg = 5.0;
  const TrackResult wide = run_track(tc);
  CHECK(tight.circle.max_glitch_m < 3e-6);  // measured 1.4 counts
  CHECK(tight.circle.max_glitch_m * 5.0 < wide.circle.max_glitch_m);
}

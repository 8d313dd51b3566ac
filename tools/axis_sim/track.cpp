// axis-sim track (docs/tracking.md): the command line, the report and its JSON, the CSV series and the plot.
#include "track.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "firmware/axis/axis.hpp"
#include "json_out.hpp"
#include "options.hpp"
#include "python_script.hpp"
#include "track_run.hpp"

namespace axis_sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

void print_help() {
  std::printf(
      "usage: axis-sim track [OPTIONS]\n"
      "\n"
      "The XY stage (sim_hal/xy_stage.hpp: X carries Y; X 4.3 kg with the paper's friction 13/10 N, Y 1.0 kg with\n"
      "6.5/5 N), each axis its own firmware instance, following a path streamed to each axis as position setpoints\n"
      "(with velocity and acceleration) at --stream-rate, interpolated per tick by the firmware's setpoint stream;\n"
      "both streams start on the same tick. Reports the circular test (ISO 230-4 style) or the contour error.\n"
      "\n"
      "path options (lengths here in mm, feeds in mm/min, as a machine tool's):\n"
      "  --path WORD             circle | square | csv [default circle]\n"
      "  --radius MM             circle radius [default 25]\n"
      "  --feed MM_PER_MIN       path speed [default 2000]; the feed rises and falls smoothly over a quarter turn\n"
      "                          (the square: half a side) before and after the measured turn\n"
      "  --direction WORD        ccw | cw [default ccw]\n"
      "  --start-angle DEG       where the tool starts on the circle, seen from its centre [default 0: on +x]\n"
      "  --side MM               square: side length [default 50]\n"
      "  --corner-radius MM      square: corner radius [default 5]\n"
      "  --path-csv FILE         csv: rows t,x,y (s, m, m; t from 0, increasing; positions relative to the first "
      "row),\n"
      "                          sent as positions only (the stream's Catmull-Rom tangents give the feed-forward)\n"
      "\n"
      "control options (besides every parameter of axis-sim --help; --compensator defaults to proposed-sampled here;\n"
      "the compensator's forces are X's, Y's are scaled by Y's friction, 0.5):\n"
      "  --plant WORD            rigid | two-mass: each axis's mass split as in axis-sim run --plant two-mass\n"
      "                          (--motor-share, --resonance-hz, --damping-ratio; 8/10)\n"
      "  --mass-scaled-gains 0|1 1: --kp and --kd are for --J (2 kg) and scale with each axis's mass [default 1]\n"
      "  --feedforward 0|1       1: Kd on v_ref - v and u_ff = B v_ref + J a_ref per axis [default 1]\n"
      "  --sliding-bracket N     while |v_ref| > --sliding-speed the law's bracket is f_hat +- N (X's; Y's scaled\n"
      "                          with its friction) instead of f_o, f_u [default 0: off]\n"
      "  --sliding-speed MM_PER_S  the reference speed above which the sliding bracket holds [default 0]\n"
      "  --ff-sign WORD          pd | sum | ff: the signal whose sign picks Table 1's column [default pd]\n"
      "  --stream-rate HZ        setpoints per second, dividing the control rate [default 1000]\n"
      "  --lead-periods N        how many setpoint periods ahead the host sends [default 3, >= 2]\n"
      "  --start-tick N          the tick both streams start on [default 10]\n"
      "  --send-velocity 0|1     circle, square: send velocity and acceleration with each setpoint [default 1]\n"
      "  --measure WORD          tool | motor: what the report measures on a two-mass axis [default tool: the load]\n"
      "  --fs-equals-fc 0|1      experiment: the stage's break-away friction equal to its Coulomb friction [0]\n"
      "  --can-velocity-shift K  send the setpoints as STREAM_POINT carries them over CAN (axisctl track): the\n"
      "                          velocity rounded to an i16 in 2^K counts/s, no acceleration [default -1: floats]\n"
      "\n"
      "output options:\n"
      "  --json                  the report as one JSON object (fields: docs/tracking.md)\n"
      "  --csv FILE              per tick: t_s, x_ref_m, x_m, y_ref_m, y_m, ux, ufx, ucx, uy, ufy, ucy (s, m, N)\n"
      "  --plot FILE.png         the polar plot of the radial deviation (magnified about the nominal circle) and each\n"
      "                          axis's y(t), u_c(t) at a reversal, by tools/plot/track_plot.py (python3-matplotlib)\n"
      "\n"
      "report: circle: radial deviation r - R over the measured turn, circularity (max - min r), its RMS and maximum\n"
      "(the contour error), and at each reversal (0 and 180 deg reverse X, 90 and 270 Y) the quadrant glitch: the\n"
      "peak of the deviation from its median within 5 deg before to 45 deg after the reversal, and its width (where\n"
      "it exceeds half the peak). Lengths in encoder counts in the table, metres in the JSON. square, csv: the RMS "
      "and\n"
      "maximum distance to the reference path. Measured on the tool side (the load of a two-mass axis).\n"
      "\n"
      "exit status: 0 success, 2 bad usage or parameters, 1 a run or output failed, 3 an axis faulted.\n");
}

bool number(const char* text, double& out) {
  char* end = nullptr;
  out = std::strtod(text, &end);
  return end != text && *end == '\0' && std::isfinite(out);
}

}  // namespace

tools_common::Json track_stream_json(const firmware::axis::StreamCounters& c) {
  tools_common::Json j;
  j["accepted"] = c.accepted;
  j["underruns"] = c.underruns;
  j["overruns"] = c.overruns;
  j["gaps"] = c.gaps;
  j["late"] = c.late;
  j["invalid"] = c.invalid;
  j["timeouts"] = c.timeouts;
  return j;
}

tools_common::Json track_report_json(const TrackConfig& tc, const TrackResult& r) {
  using tools_common::json_number;
  tools_common::Json j;
  j["command"] = "track";
  j["path"] = tc.path.kind;
  j["compensator"] = tc.base.compensator;
  j["plant"] = tc.plant;
  j["numeric"] = tc.base.numeric;
  j["measure"] = tc.measure_motor ? "motor" : "tool";
  j["fs_equals_fc"] = tc.fs_equals_fc;
  j["feedforward"] = tc.feedforward;
  j["sliding_bracket_N"] = tc.sliding_bracket_N;
  j["sliding_speed_mps"] = tc.sliding_speed_mps;
  j["ff_sign"] = tc.ff_sign;
  j["feed_mm_per_min"] = json_number(tc.path.feed_mps * 60000.0, 9);
  if (tc.path.kind == "circle") {
    j["radius_m"] = json_number(tc.path.radius_m, 9);
    j["direction"] = tc.path.ccw ? "ccw" : "cw";
    j["start_angle_deg"] = json_number(tc.path.start_angle_rad * 180.0 / kPi, 9);
  }
  j["count_m"] = json_number(r.count_m, 9);
  j["stream_rate_hz"] = json_number(tc.stream_rate_hz, 9);
  j["start_tick"] = tc.start_tick;
  if (tc.can_velocity_shift >= 0) j["can_velocity_shift"] = tc.can_velocity_shift;
  j["first_stream_tick"] = {{"x", r.first_stream_tick_x}, {"y", r.first_stream_tick_y}};
  j["rms_contour_error_m"] = json_number(r.contour.rms_m, 9);
  j["max_contour_error_m"] = json_number(r.contour.max_m, 9);
  if (tc.path.kind == "circle") {
    const auto& c = r.circle;
    j["circularity_m"] = json_number(c.circularity_m, 9);
    j["mean_radius_deviation_m"] = json_number(c.mean_radius_deviation_m, 9);
    j["baseline_m"] = json_number(c.baseline_m, 9);
    j["max_glitch_m"] = json_number(c.max_glitch_m, 9);
    tools_common::Json gl = tools_common::Json::array();
    for (const auto& g : c.glitches) {
      gl.push_back({{"angle_deg", g.angle_deg},
                    {"axis", std::string(1, g.axis)},
                    {"height_m", json_number(g.height_m, 9)},
                    {"width_deg", json_number(g.width_deg, 6)},
                    {"peak_angle_deg", json_number(g.peak_angle_deg, 6)}});
    }
    j["glitches"] = gl;
  }
  j["fault"] = {{"x", firmware::axis::to_string(static_cast<firmware::axis::Fault>(r.fault_x))},
                {"y", firmware::axis::to_string(static_cast<firmware::axis::Fault>(r.fault_y))}};
  j["stream"] = {{"x", track_stream_json(r.stream_x)}, {"y", track_stream_json(r.stream_y)}};
  return j;
}

void print_track_table(const char* tool, const TrackConfig& tc, const TrackResult& r) {
  const double c = r.count_m;
  const std::string feed = tc.path.kind == "csv"
                               ? std::string()
                               : ", feed " + std::to_string(std::lround(tc.path.feed_mps * 60000.0)) + " mm/min";
  std::printf("%s: %s%s, %s plant, %s, %s, feed-forward %s (sign of %s), 1 count = %g um\n", tool, tc.path.kind.c_str(),
              feed.c_str(), tc.plant.c_str(), tc.base.compensator.c_str(), tc.base.numeric.c_str(),
              tc.feedforward ? "on" : "off", tc.ff_sign.c_str(), c * 1e6);
  std::printf("  streams started on tick %u (x) and %u (y)\n", r.first_stream_tick_x, r.first_stream_tick_y);
  if (tc.path.kind == "circle") {
    const auto& k = r.circle;
    std::printf(
        "  radius %g mm %s: circularity %.2f counts, mean radius deviation %.2f, RMS contour error %.2f, "
        "max %.2f counts\n",
        tc.path.radius_m * 1e3, tc.path.ccw ? "ccw" : "cw", k.circularity_m / c, k.mean_radius_deviation_m / c,
        k.rms_contour_error_m / c, k.max_contour_error_m / c);
    std::printf("  %-9s %-4s %15s %11s\n", "reversal", "axis", "glitch (counts)", "width (deg)");
    for (const auto& g : k.glitches) {
      std::printf("  %7.0f   %-4c %15.2f %11.2f\n", g.angle_deg, g.axis, g.height_m / c, g.width_deg);
    }
  } else {
    std::printf("  contour error: RMS %.2f counts, max %.2f counts\n", r.contour.rms_m / c, r.contour.max_m / c);
  }
  for (int i = 0; i < 2; ++i) {
    const auto& s = i == 0 ? r.stream_x : r.stream_y;
    std::printf("  stream %c: %u setpoints, %u underruns, %u overruns, %u gaps, %u late; fault %s\n",
                i == 0 ? 'x' : 'y', s.accepted, s.underruns, s.overruns, s.gaps, s.late,
                firmware::axis::to_string(static_cast<firmware::axis::Fault>(i == 0 ? r.fault_x : r.fault_y)));
  }
}

namespace {

bool write_series(const std::string& file, const TrackResult& r) {
  std::ofstream f(file);
  f << "t_s,x_ref_m,x_m,y_ref_m,y_m,ux,ufx,ucx,uy,ufy,ucy\n";
  char line[320];
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    std::snprintf(line, sizeof line, "%.4f,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", r.t[i], r.x.ref_m[i],
                  r.x.pos_m[i], r.y.ref_m[i], r.y.pos_m[i], r.x.u[i], r.x.u_f[i], r.x.u_c[i], r.y.u[i], r.y.u_f[i],
                  r.y.u_c[i]);
    f << line;
  }
  return static_cast<bool>(f);
}

}  // namespace

int track_main(int argc, char** argv) {
  if (tools_common::wants_help(argc, argv, 2)) {
    print_help();
    return 0;
  }
  TrackConfig tc;
  std::string csv_out, png, path_csv;
  std::vector<char*> rest{argv[0], argv[1]};
  const auto fail = [](const std::string& m) {
    std::fprintf(stderr, "axis-sim track: %s\n", m.c_str());
    return 2;
  };
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    static const char* const kOwn[] = {"--path",
                                       "--radius",
                                       "--feed",
                                       "--direction",
                                       "--start-angle",
                                       "--side",
                                       "--corner-radius",
                                       "--path-csv",
                                       "--feedforward",
                                       "--ff-sign",
                                       "--stream-rate",
                                       "--lead-periods",
                                       "--start-tick",
                                       "--send-velocity",
                                       "--csv",
                                       "--plot",
                                       "--measure",
                                       "--mass-scaled-gains",
                                       "--fs-equals-fc",
                                       "--can-velocity-shift",
                                       "--sliding-bracket",
                                       "--sliding-speed"};
    bool own = false;
    for (const char* k : kOwn) own = own || a == k;
    if (!own) {
      rest.push_back(argv[i]);
      continue;
    }
    if (i + 1 >= argc) return fail(a + " needs a value");
    const std::string v = argv[++i];
    double x = 0.0;
    const bool num = number(v.c_str(), x);
    if (a == "--path") {
      if (v != "circle" && v != "square" && v != "csv") return fail("--path must be circle, square or csv");
      tc.path.kind = v;
    } else if (a == "--direction") {
      if (v != "ccw" && v != "cw") return fail("--direction must be ccw or cw");
      tc.path.ccw = v == "ccw";
    } else if (a == "--ff-sign") {
      if (v != "pd" && v != "sum" && v != "ff") return fail("--ff-sign must be pd, sum or ff");
      tc.ff_sign = v;
    } else if (a == "--measure") {
      if (v != "tool" && v != "motor") return fail("--measure must be tool or motor");
      tc.measure_motor = v == "motor";
    } else if (a == "--path-csv") {
      path_csv = v;
    } else if (a == "--csv") {
      csv_out = v;
    } else if (a == "--plot") {
      png = v;
    } else if (!num) {
      return fail("bad value for " + a + ": '" + v + "'");
    } else if (a == "--radius") {
      tc.path.radius_m = x * 1e-3;
    } else if (a == "--feed") {
      tc.path.feed_mps = x / 60000.0;
    } else if (a == "--start-angle") {
      tc.path.start_angle_rad = x * kPi / 180.0;
    } else if (a == "--side") {
      tc.path.side_m = x * 1e-3;
    } else if (a == "--corner-radius") {
      tc.path.corner_radius_m = x * 1e-3;
    } else if (a == "--feedforward" || a == "--send-velocity" || a == "--mass-scaled-gains" || a == "--fs-equals-fc") {
      if (x != 0.0 && x != 1.0) return fail(a + " must be 0 or 1");
      bool& flag = a == "--feedforward"         ? tc.feedforward
                   : a == "--send-velocity"     ? tc.send_velocity
                   : a == "--mass-scaled-gains" ? tc.mass_scaled_gains
                                                : tc.fs_equals_fc;
      flag = x != 0.0;
    } else if (a == "--sliding-bracket") {
      if (x < 0.0) return fail("--sliding-bracket must be >= 0");
      tc.sliding_bracket_N = x;
    } else if (a == "--sliding-speed") {
      if (x < 0.0) return fail("--sliding-speed must be >= 0");
      tc.sliding_speed_mps = x * 1e-3;
    } else if (a == "--stream-rate") {
      tc.stream_rate_hz = x;
    } else if (a == "--lead-periods") {
      tc.lead_periods = static_cast<int>(x);
    } else if (a == "--start-tick") {
      tc.start_tick = static_cast<int>(x);
    } else if (a == "--can-velocity-shift") {
      if (x != std::floor(x) || x < -1 || x > 15) return fail("--can-velocity-shift must be an integer in [-1, 15]");
      tc.can_velocity_shift = static_cast<int>(x);
    }
  }
  Options o;
  o.cfg.compensator = "proposed-sampled";
  if (auto err = parse_options(static_cast<int>(rest.size()), rest.data(), 2, o); !err.empty()) return fail(err);
  if (!o.csv_dir.empty() || !o.plot_dir.empty()) return fail("internal: --csv/--plot are track's own");
  if (o.cfg.compensator == "exact") return fail("track needs a firmware compensator (not exact)");
  tc.base = o.cfg;
  tc.plant = o.cfg.plant_model;
  if (tc.path.kind == "csv") {
    if (path_csv.empty()) return fail("--path csv needs --path-csv FILE");
    if (auto err = read_path_csv(path_csv, tc.path); !err.empty()) return fail(err);
  }
  TrackResult r;
  try {
    r = run_track(tc);
  } catch (const std::invalid_argument& e) {
    return fail(e.what());
  }
  const tools_common::Json j = track_report_json(tc, r);
  if (o.json) {
    std::printf("%s\n", tools_common::json_text(j).c_str());
  } else {
    print_track_table("axis-sim track", tc, r);
  }
  const std::string series = !csv_out.empty() ? csv_out : (png.empty() ? std::string() : png + ".csv");
  if (!series.empty() && !write_series(series, r)) {
    std::fprintf(stderr, "axis-sim track: cannot write %s\n", series.c_str());
    return 1;
  }
  if (!png.empty()) {
    const std::string json_file = png + ".json";
    {
      std::ofstream f(json_file);
      f << tools_common::json_text(j) << "\n";
    }
    const int rc = tools_common::run_python_script(
        "axis-sim", tools_common::script_path("AXIS_TRACK_PLOT_SCRIPT", "tools/plot/track_plot.py"),
        {"--csv", series, "--json", json_file, "--out", png, "--measure-begin", std::to_string(r.measure_begin),
         "--measure-end", std::to_string(r.measure_end)});
    if (csv_out.empty()) std::remove(series.c_str());
    std::remove(json_file.c_str());
    if (rc != 0) return rc;
    if (!o.json) std::printf("plot: %s\n", png.c_str());
  }
  return r.fault_x != 0 || r.fault_y != 0 ? 3 : 0;
}

}  // namespace axis_sim

// axisctl track (docs/tracking.md "Over CAN"): two axes follow a streamed path over CAN, with the report of
// axis-sim track (tools/axis_sim/track.hpp: the same paths, the same circular-test report and JSON fields).
#include "track_cmd.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "firmware/axis/axis.hpp"
#include "firmware/axis/setpoint_stream.hpp"
#include "track.hpp"
#include "track_metrics.hpp"
#include "track_path.hpp"
#include "track_run.hpp"
#include "values.hpp"

namespace axisctl {
namespace {

namespace protocol = firmware::protocol;
using protocol::Command;
using protocol::ParamId;
using protocol::Reply;

constexpr double kPi = 3.14159265358979323846;

std::uint8_t node_option(const Invocation& inv, const std::string& name, int fallback) {
  if (!inv.has(name)) return static_cast<std::uint8_t>(fallback);
  const long long n = parse_integer(inv.options.at(name), "--" + name);
  if (n < 1 || n > 63) throw UsageError("--" + name + " must be in 1..63");
  return static_cast<std::uint8_t>(n);
}

std::string word(const Invocation& inv, const std::string& name, const std::string& fallback,
                 const std::vector<std::string>& allowed) {
  if (!inv.has(name)) return fallback;
  const std::string v = inv.options.at(name);
  for (const auto& a : allowed) {
    if (v == a) return v;
  }
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : " | ") + a;
  throw UsageError("--" + name + " must be " + list);
}

axis_sim::PathSpec path_spec(const Invocation& inv) {
  axis_sim::PathSpec p;
  p.kind = word(inv, "path", "circle", {"circle", "square", "csv"});
  p.radius_m = inv.number("radius", 25.0) * 1e-3;
  p.feed_mps = inv.number("feed", 2000.0) / 60000.0;
  p.ccw = word(inv, "direction", "ccw", {"ccw", "cw"}) == "ccw";
  p.start_angle_rad = inv.number("start-angle", 0.0) * kPi / 180.0;
  p.side_m = inv.number("side", 50.0) * 1e-3;
  p.corner_radius_m = inv.number("corner-radius", 5.0) * 1e-3;
  if (p.kind == "csv") {
    if (!inv.has("path-csv")) throw UsageError("--path csv needs --path-csv FILE");
    if (const std::string err = axis_sim::read_path_csv(inv.options.at("path-csv"), p); !err.empty()) {
      throw UsageError(err);
    }
  }
  return p;
}

// One axis's side of the stream: what the host sent and what the node reported.
struct AxisSide {
  std::uint8_t node = 0;
  char name = 'x';
  double mpc = 1e-6;
  std::int32_t origin = 0;  // the axis's position when the stream began: the path's (0, 0)
  int next = 0;             // the next setpoint to send
  protocol::StreamStatus stream{};
  bool stream_seen = false;
  std::vector<Reply> errors;  // ERROR replies to the stream's frames
  long first_active = -1;     // the relative tick (from the releasing SYNC) of the first STATUS with stream_active
  std::uint16_t first_active_motion_tick = 0;
  protocol::Status last_status{};
};

// An f32 parameter as the decimal it was set from (1e-6 arrives as 9.99999997e-07): 7 significant digits.
double f32_value(double v) {
  char t[32];
  std::snprintf(t, sizeof t, "%.7g", v);
  return std::strtod(t, nullptr);
}

bool is_stream_command(std::uint8_t cmd) {
  return cmd >= static_cast<std::uint8_t>(Command::stream_begin) &&
         cmd <= static_cast<std::uint8_t>(Command::stream_abort);
}

void abort_streams(Client& client, const std::vector<AxisSide*>& axes) {
  for (auto* a : axes) {
    try {
      client.send(protocol::encode_simple(a->node, Command::stream_abort));
    } catch (const Failure&) {  // reporting the first failure matters more
    }
  }
}

}  // namespace

int track(const Invocation& inv, Client& client) {
  AxisSide ax, ay;
  ax.node = node_option(inv, "x-node", 1);
  ay.node = node_option(inv, "y-node", 2);
  ay.name = 'y';
  if (ax.node == ay.node) throw UsageError("--x-node and --y-node must differ");
  axis_sim::TrackConfig tc;  // the report's settings, as axis-sim track's
  tc.path = path_spec(inv);
  const axis_sim::Path path(tc.path);
  tc.stream_rate_hz = inv.number("stream-rate", 1000.0);
  const bool lockstep = inv.global.lockstep;
  tc.lead_periods = static_cast<int>(inv.number("lead-periods", lockstep ? 3.0 : 28.0));
  tc.start_tick = static_cast<int>(inv.number("start-after", 10.0));
  tc.settle_s = inv.number("settle", 0.2);
  const double timeout_ticks = inv.number("stream-timeout", 100.0);
  tc.send_velocity = !inv.has("no-velocity") && tc.path.kind != "csv";
  if (tc.lead_periods < 2 || tc.lead_periods > 30) throw UsageError("--lead-periods must be in [2, 30]");
  if (tc.start_tick < 1 || tc.start_tick > 100000) throw UsageError("--start-after must be in [1, 100000]");
  if (!(tc.settle_s >= 0.0 && tc.settle_s <= 60.0)) throw UsageError("--settle must be in [0, 60] s");
  if (!(timeout_ticks >= 10.0 && timeout_ticks <= 2550.0) || std::fmod(timeout_ticks, 10.0) != 0.0) {
    throw UsageError("--stream-timeout must be a multiple of 10 in [10, 2550] ticks");
  }

  // The nodes: their scale, rate and law.
  std::vector<AxisSide*> axes{&ax, &ay};
  for (auto* a : axes) a->mpc = f32_value(client.get_float(a->node, ParamId::metres_per_count));
  const double rate = client.get_float(ax.node, ParamId::control_rate_hz);
  if (client.get_float(ay.node, ParamId::control_rate_hz) != rate) {
    throw Failure(kExitRefused, "the two nodes run at different control rates");
  }
  const double ratio = rate / tc.stream_rate_hz;
  const auto period = static_cast<std::int32_t>(std::llround(ratio));
  if (!(tc.stream_rate_hz > 0.0) || period < 1 || std::fabs(ratio - static_cast<double>(period)) > 1e-9 ||
      period > protocol::kStreamMaxPeriodTicks) {
    throw UsageError("--stream-rate must divide the node's control rate (" + std::to_string(rate) +
                     " Hz; 1 to 1000 ticks per setpoint)");
  }
  tc.base.control_rate_hz = rate;
  tc.base.encoder_resolution_m = ax.mpc;
  {
    const auto id = static_cast<std::uint8_t>(ParamId::compensator);
    const protocol::ParamValue v = client.get_param(ax.node, id);
    const auto* info = protocol::find_param(id);
    tc.base.compensator = info != nullptr ? param_value_name(*info, v) : std::to_string(v.as_int());
  }
  tc.plant = "node";  // the nodes' own plants: not known over the bus
  tc.base.numeric = "node";
  // The velocity unit: the smallest 2^k counts/s in which the feed fits an i16.
  const int shift = tc.send_velocity ? axis_sim::can_velocity_shift_for(tc.path.feed_mps / ax.mpc) : 0;
  tc.can_velocity_shift = tc.send_velocity ? shift : -1;

  // Enable both and wait until both are enabled; their positions are the path's origin.
  client.command_all({{ax.node, protocol::encode_simple(ax.node, Command::enable), "enable"},
                      {ay.node, protocol::encode_simple(ay.node, Command::enable), "enable"}});
  for (int i = 0;; ++i) {
    const auto pairs = client.next_pairs({ax.node, ay.node}, 1);
    bool both = true;
    for (std::size_t k = 0; k < 2; ++k) {
      const auto state = static_cast<firmware::axis::AxisState>(pairs[k].status.state);
      if (state == firmware::axis::AxisState::fault) {
        throw Failure(kExitFaulted,
                      "node " + std::to_string(pairs[k].node) + " is in fault: " + fault_name(pairs[k].status.fault));
      }
      both = both && state == firmware::axis::AxisState::enabled;
      axes[k]->origin = pairs[k].status.position_counts;
    }
    if (both) break;
    if (i > 2000) throw Failure(kExitTimeout, "the axes did not become enabled");
  }

  // Both streams begin, released by one SYNC: start_after ticks after it on both nodes.
  protocol::StreamBegin b;
  b.start = static_cast<std::uint32_t>(tc.start_tick);
  b.period_ticks = static_cast<std::uint16_t>(period);
  b.timeout_10ticks = static_cast<std::uint8_t>(timeout_ticks / 10.0);
  b.start_on_sync = true;
  b.velocity_shift = static_cast<std::uint8_t>(shift);
  client.command_all({{ax.node, protocol::encode_stream_begin(ax.node, b), "stream_begin"},
                      {ay.node, protocol::encode_stream_begin(ay.node, b), "stream_begin"}});

  client.observer = [&](const Reply& r) {
    for (auto* a : axes) {
      if (r.node != a->node) continue;
      if (r.kind == Reply::Kind::stream_status) {
        a->stream = r.stream;
        a->stream_seen = true;
      }
      if (r.kind == Reply::Kind::error && is_stream_command(r.error_command)) a->errors.push_back(r);
    }
  };

  const double count = ax.mpc, dt = 1.0 / rate, t_setpoint = period * dt;
  const int last = static_cast<int>(std::ceil(path.duration_s() / t_setpoint - 1e-9));
  const auto send_point = [&](AxisSide& a, int i) {
    const axis_sim::PathSample p = path.at(std::min(i * t_setpoint, path.duration_s()));
    const bool is_x = a.name == 'x';
    protocol::StreamPoint sp;
    sp.sequence = static_cast<std::uint16_t>(i);
    sp.position_counts = a.origin + static_cast<std::int32_t>(std::llround((is_x ? p.x_m : p.y_m) / a.mpc));
    sp.has_velocity = tc.send_velocity;
    // As axis-sim track --can-velocity-shift computes it (the float velocity, then the field).
    sp.velocity = axis_sim::can_velocity_field(static_cast<float>((is_x ? p.vx_mps : p.vy_mps) / a.mpc), shift);
    sp.last = i == last;
    client.send(protocol::encode_stream_point(a.node, sp));
  };
  // Sends every setpoint due by relative tick j (the rule of axis-sim track: lead_periods periods ahead).
  const auto send_due = [&](long j) {
    for (auto* a : axes) {
      while (a->next <= last &&
             tc.start_tick + static_cast<long>(a->next) * period <= j + static_cast<long>(tc.lead_periods) * period) {
        send_point(*a, a->next);
        a->next++;
      }
    }
  };

  axis_sim::TrackResult res;
  res.count_m = count;
  res.centre_x_m = path.centre_x_m();
  res.centre_y_m = path.centre_y_m();
  std::vector<long> rel_ticks;
  std::vector<std::uint16_t> ticks_x, ticks_y;
  std::vector<std::int32_t> counts_x, counts_y;
  std::vector<std::uint8_t> flags_x, flags_y;
  const long total =
      static_cast<long>(tc.start_tick) + static_cast<long>(std::ceil((path.duration_s() + tc.settle_s) * rate));
  // j: the relative tick of the pair (the sample's time); per_axis: each axis's own (real time: from its MOTION tick).
  const auto record = [&](long j, const std::vector<StatusPair>& pairs, const long* per_axis = nullptr) {
    rel_ticks.push_back(j);
    res.t.push_back(static_cast<double>(j - 1) * dt);
    for (std::size_t k = 0; k < 2; ++k) {
      AxisSide& a = *axes[k];
      const StatusPair& p = pairs[k];
      a.last_status = p.status;
      if (a.first_active < 0 && (p.status.flags & protocol::kFlagStreamActive) != 0) {
        a.first_active = per_axis != nullptr ? per_axis[k] : j;
        a.first_active_motion_tick = p.motion.tick;
      }
      axis_sim::AxisSeries& s = k == 0 ? res.x : res.y;
      const axis_sim::PathSample r =
          path.at(std::clamp(static_cast<double>(j - tc.start_tick) * dt, 0.0, path.duration_s()));
      s.pos_m.push_back(static_cast<double>(p.status.position_counts - a.origin) * a.mpc);
      s.ref_m.push_back(k == 0 ? r.x_m : r.y_m);
      s.u.push_back(p.motion.u);
      s.u_c.push_back(p.motion.u_c);
      s.u_f.push_back(p.motion.u_c - p.motion.u);  // the compensation and the feed-forward: not on the bus apart
      (k == 0 ? ticks_x : ticks_y).push_back(p.motion.tick);
      (k == 0 ? counts_x : counts_y).push_back(p.status.position_counts);
      (k == 0 ? flags_x : flags_y).push_back(p.status.flags);
    }
  };
  // Stops at the first refused frame or fault: both streams aborted, the reason on stderr.
  const auto check = [&]() {
    for (auto* a : axes) {
      if (!a->errors.empty()) {
        const Reply& e = a->errors.front();
        abort_streams(client, axes);
        std::string what =
            e.error_command == static_cast<std::uint8_t>(Command::stream_begin) ? "STREAM_BEGIN" : "a STREAM_POINT";
        throw Failure(kExitRefused, "node " + std::to_string(a->node) + " (" + a->name + ") refused " + what + ": " +
                                        error_text(e) + " (after " + std::to_string(a->next) + " setpoints sent)");
      }
      const auto state = static_cast<firmware::axis::AxisState>(a->last_status.state);
      if (state == firmware::axis::AxisState::fault) {
        abort_streams(client, axes);
        throw Failure(kExitFaulted,
                      "node " + std::to_string(a->node) + " (" + a->name + ") faulted during the stream: " +
                          fault_name(a->last_status.fault) + " at " + std::to_string(a->last_status.position_counts) +
                          " counts (stream: " + std::to_string(a->stream.underruns) + " underruns, " +
                          std::to_string(a->stream.gaps) + " gaps, " + std::to_string(a->stream.late) + " late)");
      }
      if (state != firmware::axis::AxisState::enabled) {
        abort_streams(client, axes);
        throw Failure(kExitFaulted, "node " + std::to_string(a->node) + " was disabled during the stream");
      }
    }
  };

  send_due(0);
  if (lockstep) {
    // The releasing SYNC is the first tick's: relative tick j is the j-th tick after it.
    for (long j = 1; j <= total; ++j) {
      if (j > 1) send_due(j);  // (j = 1: sent before the SYNC with send_due(0), which covers it)
      const auto pairs = client.next_pairs({ax.node, ay.node}, 1);
      record(j, pairs);
      check();
    }
  } else {
    // Paced by the nodes' own ticks (MOTION's tick field, at the status rate), not by the host's clock: a node that
    // runs slower than real time (a loaded host, a VM) would otherwise be sent more than its buffer holds. Relative
    // tick j counts from the last MOTION before the releasing SYNC, which the node handles a few ticks later (up to
    // one status period): j runs early by that much, so the points go out that much further ahead (lead_periods must
    // cover it and the bus's latency: 28 periods by default, within the node's 32 segments; 16 underran at 1 kHz in
    // the VM) and the samples sit up to that much early.
    const auto before = client.next_pairs({ax.node, ay.node}, 1);
    const std::uint16_t t0[2] = {before[0].motion.tick, before[1].motion.tick};
    client.send(protocol::encode_sync(1));  // releases both streams; a real-time node runs on its own clock
    for (;;) {
      const auto pairs = client.next_pairs({ax.node, ay.node}, 1);
      const long jx = static_cast<std::uint16_t>(pairs[0].motion.tick - t0[0]);
      const long jy = static_cast<std::uint16_t>(pairs[1].motion.tick - t0[1]);
      const long j = std::max(1L, std::min(jx, jy));
      const long per_axis[2] = {jx, jy};
      record(j, pairs, per_axis);
      check();
      if (j > total) break;
      send_due(j);
    }
  }
  client.observer = nullptr;

  // The report, as axis-sim track's, on the samples of the measured part.
  const auto index_of = [&](double tau) {
    const long j = tc.start_tick + std::lround(tau * rate);
    return static_cast<std::size_t>(std::lower_bound(rel_ticks.begin(), rel_ticks.end(), j) - rel_ticks.begin());
  };
  res.measure_begin = index_of(path.measure_from_s());
  res.measure_end = std::min(res.t.size(), index_of(path.measure_to_s()) + 1);
  if (!axis_sim::report_measured(res, path, tc.path)) {
    throw Failure(kExitTimeout, "too few samples in the measured part of the path");
  }
  res.fault_x = ax.last_status.fault;
  res.fault_y = ay.last_status.fault;
  for (auto* a : axes) {
    firmware::axis::StreamCounters& c = a == &ax ? res.stream_x : res.stream_y;
    c.accepted = a->stream.accepted;
    c.underruns = a->stream.underruns;
    c.overruns = a->stream.overruns;
    c.gaps = a->stream.gaps;
    c.late = a->stream.late;
    c.invalid = a->stream.invalid;
  }
  res.first_stream_tick_x = static_cast<std::uint32_t>(std::max(0L, ax.first_active));
  res.first_stream_tick_y = static_cast<std::uint32_t>(std::max(0L, ay.first_active));
  // In lock-step the start tick is exact and checked. In real time each node runs its own clock and the first STATUS
  // with stream_active comes up to a status period after the start: not checked (reported).
  const bool same_tick = !lockstep || (ax.first_active >= 0 && ax.first_active == ay.first_active &&
                                       ax.first_active_motion_tick == ay.first_active_motion_tick);

  tools_common::Json j = axis_sim::track_report_json(tc, res);
  j["transport"] = lockstep ? "can-lockstep" : "can";
  j["nodes"] = {{"x", ax.node}, {"y", ay.node}};
  j["velocity_shift"] = tc.send_velocity ? shift : -1;
  j["lead_periods"] = tc.lead_periods;
  j["first_stream_motion_tick"] = {{"x", ax.first_active_motion_tick}, {"y", ay.first_active_motion_tick}};
  j["same_start_tick"] = same_tick;  // real time: true, not checked
  j["origin_counts"] = {{"x", ax.origin}, {"y", ay.origin}};
  j["samples"] = res.t.size();
  if (inv.global.json) {
    std::printf("%s\n", tools_common::json_text(j).c_str());
  } else {
    axis_sim::print_track_table("axisctl track", tc, res);
    std::printf(
        "  over CAN%s: nodes %u (x) and %u (y), %g Hz stream (%d ticks per setpoint), velocity in 2^%d "
        "counts/s%s\n",
        lockstep ? " in lock-step" : "", ax.node, ay.node, tc.stream_rate_hz, period, shift,
        tc.send_velocity ? "" : " (not sent)");
    std::printf(
        "  first tick with the stream driving: MOTION tick %u (x), %u (y), %ld and %ld ticks after the "
        "releasing SYNC: %s\n",
        ax.first_active_motion_tick, ay.first_active_motion_tick, ax.first_active, ay.first_active,
        !lockstep   ? "real time, not checked (a status period's resolution)"
        : same_tick ? "the same tick"
                    : "NOT the same tick");
  }
  if (inv.has("csv")) {
    std::ofstream f(inv.options.at("csv"));
    f << "tick_x,tick_y,t_s,x_counts,y_counts,x_m,y_m,ux,ucx,uy,ucy,flags_x,flags_y\n";
    char line[320];
    for (std::size_t i = 0; i < res.t.size(); ++i) {
      std::snprintf(line, sizeof line, "%u,%u,%.4f,%" PRId32 ",%" PRId32 ",%.9g,%.9g,%.6g,%.6g,%.6g,%.6g,%u,%u\n",
                    ticks_x[i], ticks_y[i], static_cast<double>(rel_ticks[i] - tc.start_tick) * dt, counts_x[i],
                    counts_y[i], res.x.pos_m[i], res.y.pos_m[i], res.x.u[i], res.x.u_c[i], res.y.u[i], res.y.u_c[i],
                    flags_x[i], flags_y[i]);
      f << line;
    }
    if (!f) throw Failure(kExitUsage, "cannot write " + inv.options.at("csv"));
  }
  if (!same_tick) {
    throw Failure(kExitFaulted, "the two streams did not start on the same tick (x: relative " +
                                    std::to_string(ax.first_active) + ", y: " + std::to_string(ay.first_active) + ")");
  }
  if (res.stream_x.underruns + res.stream_y.underruns > 0) {
    throw Failure(kExitFaulted, "a stream underran (x " + std::to_string(res.stream_x.underruns) + ", y " +
                                    std::to_string(res.stream_y.underruns) + "): the host fell behind");
  }
  return kExitOk;
}

}  // namespace axisctl

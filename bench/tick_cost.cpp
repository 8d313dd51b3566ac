// The firmware tick's cost: runs Axis::tick() N times against a drive replaying a recorded-like encoder trace (a
// step response with stick-slip hops, so every compensator branch is taken). Run it under callgrind to count
// instructions per tick (tools/bench does): `valgrind --tool=callgrind --collect-atstart=no
// --toggle-collect='firmware::axis::Axis::tick()' build/host/bin/tick-cost`.
// Without valgrind it prints nanoseconds per tick (host wall clock, indicative only).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "firmware/axis/axis.hpp"
#include "firmware/axis/control_law.hpp"
#include "firmware/axis/setpoint_stream.hpp"
#include "replay_drive.hpp"

namespace {

constexpr int kTrace = bench::ReplayDrive::kTrace;

bench::ReplayDrive drive;

// Instructions are counted inside firmware::axis::BasicAxis<N>::tick() (tools/bench).
// Tracking (issue 14): --feedforward gives the axis a moving reference every tick (set_reference, outside tick());
// --stream takes it from a SetpointStream whose step() runs with the tick in stream_tick(), which callgrind can count
// by name ('*stream_tick*'), tick() included. The host's pushes (the main loop's work) stay outside both.
firmware::axis::SetpointStream<32> stream;

template <typename N>
[[gnu::noinline]] void stream_tick(firmware::axis::BasicAxis<N>& axis) {
  const firmware::axis::StreamReference r = stream.step(axis.telemetry().tick + 1);
  if (r.active) axis.set_reference(r.position_counts, r.velocity_cps, r.accel_cps2);
  axis.tick();
}

template <typename N>
double run(firmware::axis::AxisParams p, long n, int delay, bool ff, bool use_stream) {
  p.stability.delay_ticks = delay;  // the axis passes max(this, the drive's) to the compensator
  static firmware::axis::BasicAxis<N> axis(drive);
  if (axis.configure(p) != firmware::axis::ParamError::ok) return -1.0;
  axis.enable();
  axis.set_target_counts(1000);
  if (use_stream) {
    firmware::axis::StreamConfig sc;
    sc.start_tick = 1;
    stream.begin(sc);
  }
  long sent = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < n; ++k) {
    // A slow sine of 1000 counts about the trace's target, one setpoint per tick, kept 3 ahead.
    const auto at = [](long i) {
      return 1000.0 + 500.0 * std::sin(2.0 * 3.14159265 * static_cast<double>(i) / 4000.0);
    };
    if (use_stream) {
      while (sent <= k + 3) {
        firmware::axis::StreamSetpoint sp;
        sp.sequence = static_cast<std::uint16_t>(sent);
        sp.position_counts = static_cast<std::int32_t>(at(sent));
        sp.has_velocity = true;
        sp.velocity_cps = static_cast<float>((at(sent + 1) - at(sent - 1)) * 500.0);
        if (stream.push(sp) != firmware::axis::StreamPush::ok) break;
        ++sent;
      }
      stream_tick(axis);
      continue;
    }
    if (ff)
      axis.set_reference(static_cast<std::int32_t>(at(k)), static_cast<float>((at(k + 1) - at(k - 1)) * 500.0), 0.0F);
    axis.tick();
  }
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(n);
}

// PD plus compensator alone (control_law.hpp: from the error and the velocity estimate to u_c), kept out of line so
// that callgrind can count it by name. The velocity arrives already in the law's number type, as from the estimator.
template <typename N>
[[gnu::noinline]] typename N::Value law_step(const firmware::axis::LawConfig<N>& c,
                                             firmware::control::Compensator<N>& comp, std::int32_t e,
                                             typename N::Value v, int v_sign) {
  return firmware::axis::control_law(c, comp, e, v, v_sign).u_c;
}

// The same at a delay d >= 1 with proposed-sampled (the axis's tick runs control_law_delayed there); the name
// matches the same callgrind toggle ('*law_step*').
template <typename N>
[[gnu::noinline]] typename N::Value law_step_delayed(const firmware::axis::LawConfig<N>& c,
                                                     firmware::control::Compensator<N>& comp, std::int32_t e,
                                                     typename N::Value v, int v_sign) {
  return firmware::axis::control_law_delayed(c, comp, e, v, v_sign).u_c;
}

template <typename N>
double run_law(const firmware::axis::AxisParams& p, long n, int delay) {
  firmware::axis::LawConfig<N> c;
  c.kp_per_count = N::gain(p.gains.kp * p.metres_per_count);
  c.kd_per_cpw = N::gain(p.gains.kd * p.metres_per_count * p.control_rate_hz);
  c.torque_limit = N::value(p.torque_limit);
  c.neg_torque_limit = N::value(-p.torque_limit);
  firmware::control::Compensator<N> comp;
  comp.configure(p.compensator, p.control_rate_hz, 1.0F / (p.metres_per_count * p.control_rate_hz), delay);
  float sum = 0.0F;
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k & (kTrace - 1));
    const std::int32_t pos = drive.trace[i];
    const std::int32_t prev = drive.trace[(i + kTrace - 1) & (kTrace - 1)];
    const std::int32_t d = pos - prev;
    const int v_sign = d > 0 ? 1 : (d < 0 ? -1 : 0);
    sum += N::to_float(comp.delayed() ? law_step_delayed<N>(c, comp, 1000 - pos, N::from_counts(d), v_sign)
                                      : law_step<N>(c, comp, 1000 - pos, N::from_counts(d), v_sign));
  }
  const auto t1 = std::chrono::steady_clock::now();
  drive.sink += sum;
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(n);
}

}  // namespace

int main(int argc, char** argv) {
  long n = 100000;
  const char* kind = "proposed";
  bool fixed = false;
  bool law_only = false;
  int delay = 0;
  int coulomb = -1;  // -1: the firmware's default
  const char* source = "encoder";
  int observer_sign = firmware::axis::VelocityObserverParams{}.sign_from_observer ? 1 : 0;
  bool table = false;
  bool ff = false, use_stream = false;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--help")) {
      std::printf(
          "usage: tick-cost [--ticks N] [--compensator none|conventional|kubo|proposed|proposed-sampled]\n"
          "                 [--numeric float|fixed] [--law-only] [--delay D] [--coulomb-online 0|1]\n"
          "                 [--velocity-source encoder|observer] [--observer-sign 0|1 (default: shipped)]\n"
          "                 [--friction-table 0|1]\n"
          "--friction-table 0|1: 1 runs with a rippled friction table over the trace's travel (9/10).\n"
          "                 [--feedforward 0|1] [--stream 0|1]\n"
          "--feedforward 1: the tracking law (feed-forward on, J = 2, B = 1) on a moving reference set every tick;\n"
          "--stream 1: the same reference from a SetpointStream, step() and tick() in stream_tick() (count it by\n"
          "           that name under callgrind; tick() alone by its own).\n"
          "--law-only: PD plus compensator alone (law_step), without feedback, estimator and drive calls.\n"
          "--delay D: the loop's transport delay in ticks (default 0), as configured for the compensator (at D >= 1\n"
          "           proposed-sampled holds off over the delay and ramps at breakaway_ramp_delayed_Nps).\n"
          "--coulomb-online: the on-line Coulomb bound of proposed / proposed-sampled (default 1, the firmware's).\n"
          "--velocity-source: the count difference (default) or the velocity observer (VelocitySource::observer,\n"
          "           shipped tuning); --observer-sign 1: the compensator's v sign from the observer too.\n"
          "Runs the firmware tick N times (default 100000) against a replayed encoder trace and prints ns/tick.\n"
          "Under callgrind (see tools/bench) it gives instructions per tick.\n");
      return 0;
    }
    if (!std::strcmp(argv[a], "--ticks") && a + 1 < argc) n = std::atol(argv[++a]);
    if (!std::strcmp(argv[a], "--compensator") && a + 1 < argc) kind = argv[++a];
    if (!std::strcmp(argv[a], "--numeric") && a + 1 < argc) fixed = !std::strcmp(argv[++a], "fixed");
    if (!std::strcmp(argv[a], "--law-only")) law_only = true;
    if (!std::strcmp(argv[a], "--delay") && a + 1 < argc) delay = std::atoi(argv[++a]);
    if (!std::strcmp(argv[a], "--coulomb-online") && a + 1 < argc) coulomb = std::atoi(argv[++a]);
    if (!std::strcmp(argv[a], "--velocity-source") && a + 1 < argc) source = argv[++a];
    if (!std::strcmp(argv[a], "--observer-sign") && a + 1 < argc) observer_sign = std::atoi(argv[++a]);
    if (!std::strcmp(argv[a], "--friction-table") && a + 1 < argc) table = std::atoi(argv[++a]) != 0;
    if (!std::strcmp(argv[a], "--feedforward") && a + 1 < argc) ff = std::atoi(argv[++a]) != 0;
    if (!std::strcmp(argv[a], "--stream") && a + 1 < argc) use_stream = std::atoi(argv[++a]) != 0;
  }
  firmware::axis::AxisParams p;
  if (coulomb >= 0) p.compensator.coulomb_online = coulomb != 0;
  using firmware::control::CompensatorKind;
  p.compensator.kind = !std::strcmp(kind, "none")               ? CompensatorKind::none
                       : !std::strcmp(kind, "conventional")     ? CompensatorKind::conventional
                       : !std::strcmp(kind, "kubo")             ? CompensatorKind::kubo
                       : !std::strcmp(kind, "proposed-sampled") ? CompensatorKind::proposed_sampled
                                                                : CompensatorKind::proposed;
  p.compensator.breakaway_ramp_Nps = 2000.0F;
  p.compensator.conventional_f_pos = p.compensator.conventional_f_neg = 14.0F;
  p.compensator.kubo_threshold_mps = 1e-3F;
  p.compensator.fo_pos = p.compensator.fo_neg = 19.5F;
  p.compensator.fu_pos = p.compensator.fu_neg = 5.0F;
  if (table) {  // a rippled table over the trace's travel (0..1000 counts): read again as the position moves
    auto& t = p.friction_table;
    t.enabled = true;
    t.start_counts = -2000;
    t.cell_counts = 500;
    t.cells = 8;
    for (int i = 0; i <= t.cells; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const float r = 1.0F + 0.2F * std::sin(0.8F * static_cast<float>(i));
      t.fs_pos_N[k] = t.fs_neg_N[k] = 13.0F * r;
      t.fc_pos_N[k] = t.fc_neg_N[k] = 10.0F * r;
    }
  }
  if (!std::strcmp(source, "observer")) {
    p.velocity_source = firmware::axis::VelocitySource::observer;
    p.observer.sign_from_observer = observer_sign != 0;
  }
  if (use_stream) ff = true;
  if (ff) {
    p.feedforward.enabled = true;
    p.feedforward.viscous_Nspm = 1.0F;
    p.feedforward.inertia_kg = 2.0F;
  }
  using firmware::control::FixedNumeric;
  using firmware::control::FloatNumeric;
  const double ns = law_only ? (fixed ? run_law<FixedNumeric>(p, n, delay) : run_law<FloatNumeric>(p, n, delay))
                             : (fixed ? run<FixedNumeric>(p, n, delay, ff, use_stream)
                                      : run<FloatNumeric>(p, n, delay, ff, use_stream));
  if (ns < 0) return 1;
  std::printf(
      "tick-cost: compensator %s, numeric %s, delay %d, velocity %s%s%s, %ld ticks, %.1f ns/tick (checksum %g)\n", kind,
      fixed ? "fixed" : "float", delay, source, observer_sign != 0 ? " (its sign)" : "",
      table ? ", friction table" : "", n, ns, static_cast<double>(drive.sink));
  return 0;
}

// The CAN path in the emulator (QEMU netduinoplus2): the node, the CiA 402 master and the simulated CiA 402 drive
// in one image (tools/axis_image/can_loop), the controller's tick from the real SysTick interrupt.
//   Phase 1, "case" lines: each case of can_loop with the tick and the drive in the interrupt and the host and the
//   controller's main loop after it, one pass per period (an interrupt that finds the main loop unfinished is an
//   overrun: exit 1). The lines must equal the host twin's (can-loop-host) bit for bit.
//   Phase 2, "busy" lines: the main loop writes parameters back to back (each runs the stability certificate in
//   software double) while the tick keeps the axis on a move, preempting the main loop wherever it is. Measured:
//   each write's instructions (the interrupts' share taken out), the tick's entry lateness next to phase 1's (the
//   jitter a parameter write adds: none but the emulator's own), the tick's length, and that the axis ends where it
//   was sent with every write taken over.
// "cost" lines: instructions per tick (SysTick counts under -icount; docs/performance.md).
#include <cstdint>
#include <optional>

#include "can_loop.hpp"
#include "hal/stm32/clock_tree.hpp"
#include "hal/stm32/regs.hpp"
#include "hal/stm32/semihosting.hpp"
#include "hal/stm32/systick.hpp"

#ifndef AXIS_EMU_ICOUNT_SHIFT
#error "AXIS_EMU_ICOUNT_SHIFT: the -icount shift the image is run with"
#endif

namespace {

namespace stm = hal::stm32;
using sim_hal::emu::Line;

std::optional<axis_image::CanLoop> g_loop;
volatile bool g_active = false;  // the tick may run the loop
volatile bool g_gated = true;    // phase 1: the tick runs only after the main loop's pass (g_ready)
volatile bool g_ready = false;
volatile std::uint32_t g_done = 0;
volatile std::uint32_t g_skipped = 0;
volatile std::uint32_t g_isr_counts = 0;
volatile std::uint32_t g_last_isr = 0, g_last_drive = 0,
                       g_last_host = 0;  // the interrupt's counts from its entry to the hook's end, summed

std::uint32_t val() { return stm::systick::VAL(); }
inline void barrier() { asm volatile("" ::: "memory"); }

struct Stat {
  std::uint32_t n = 0, min = 0xFFFFFFFFU, max = 0;
  double sum = 0.0;
  void add(std::uint32_t v) {
    ++n;
    if (v < min) min = v;
    if (v > max) max = v;
    sum += v;
  }
};
// Written by the tick only (phase 1 and 2 each have their own).
struct TickStats {
  Stat lateness, isr, drive_in, node, sync_out;
};
TickStats g_tick_stats[2];
volatile int g_phase = 0;

void on_tick() {
  if (!g_active) return;
  if (g_gated && !g_ready) {
    g_skipped = g_skipped + 1U;
    return;
  }
  g_ready = false;
  barrier();
  const std::uint32_t entry = stm::systick_last_sample().entry;  // this run's: the handler samples it first
  axis_image::CanLoop::TickSplit split;
  g_loop->tick(val, &split);
  const std::uint32_t t1 = val();
  g_loop->drive();  // another device: not the controller's cost
  const std::uint32_t t2 = val();
  barrier();
  TickStats& s = g_tick_stats[g_phase];
  s.lateness.add(stm::systick_period_counts() - 1U - entry);
  s.isr.add(entry - t1);  // the handler's entry to the end of the controller's tick
  s.drive_in.add(split.drive_in);
  s.node.add(split.node);
  s.sync_out.add(split.sync_out);
  g_isr_counts = g_isr_counts + (entry - t2);
  g_last_isr = entry - t2;
  g_last_drive = t1 - t2;
  g_done = g_done + 1U;
}

double g_counts_per_instruction = 1.0;

void print_stat(const char* prefix, const char* what, const Stat& s) {
  Line l;
  l.str(prefix).str(" ").str(what).str(" instructions min ").fixed1(s.min / g_counts_per_instruction);
  l.str(" mean ").fixed1(s.n > 0 ? s.sum / s.n / g_counts_per_instruction : 0.0);
  l.str(" max ").fixed1(s.max / g_counts_per_instruction).str(" n ").num(s.n).end();
  stm::semihosting::write0(l.c_str());
}

// Counts since systick_start as one number (a consistent pair of the tick count and VAL).
std::uint64_t now_counts() {
  for (;;) {
    const std::uint32_t t = stm::systick_ticks();
    const std::uint32_t v = val();
    if (t == stm::systick_ticks()) {
      return static_cast<std::uint64_t>(t) * stm::systick_period_counts() + (stm::systick_period_counts() - 1U - v);
    }
  }
}

int phase1() {
  Stat service_one;  // the main loop's handling of exactly one frame (a MOVE, an ENABLE, ...)
  for (std::size_t i = 0; i < axis_image::can_loop_case_count(); ++i) {
    g_loop.emplace();
    g_loop->set_service_probe(val);
    if (!g_loop->start(axis_image::can_loop_case_at(i))) return 1;
    std::uint32_t seen = g_done;
    barrier();
    g_ready = true;
    g_active = true;
    bool more = true;
    while (more) {
      while (g_done == seen && g_skipped == 0) stm::wfi();
      if (g_skipped != 0) {
        g_active = false;
        Line l;
        l.str("overrun: the main loop missed ").num(g_skipped).str(" tick(s) after tick ").num(g_done);
        l.str(" last isr ").num(g_last_isr).str(" drive ").num(g_last_drive).str(" host ").num(g_last_host);
        stm::semihosting::write0(l.end().c_str());
        return 1;
      }
      seen = g_done;
      const std::uint32_t ticks_before = stm::systick_ticks();
      const std::uint64_t h0 = now_counts();
      more = g_loop->host();
      g_last_host = static_cast<std::uint32_t>(now_counts() - h0);
      if (g_loop->last_service_frames() == 1 && stm::systick_ticks() == ticks_before) {
        service_one.add(g_loop->last_service_counts());
      }
      barrier();
      if (!more) g_active = false;
      g_ready = true;
    }
    stm::semihosting::write0(g_loop->summary().c_str());
  }
  print_stat("cost", "main_loop_one_frame", service_one);
  return 0;
}

int phase2() {
  namespace protocol = firmware::protocol;
  constexpr std::uint8_t kNode = axis_image::CanLoop::kNode;
  constexpr int kWrites = 8;
  g_loop.emplace();
  static constexpr axis_image::ScriptStep kNothing[] = {{0, axis_image::ScriptStep::Kind::heartbeat, 0}};
  static constexpr axis_image::CanLoopCase kBusy = {"busy", 0.0, kNothing, 1, 0xFFFFFFFFU};
  if (!g_loop->start(kBusy)) return 1;
  g_loop->deafen_host();
  g_phase = 1;
  g_gated = false;  // the tick runs whenever it is due, preempting the main loop anywhere
  g_active = true;
  const std::uint32_t base = g_done;  // ticks of phase 1 included
  const auto wait_ticks = [base](std::uint32_t until) {
    while (g_done - base < until) stm::wfi();
  };
  // The main loop takes the host's frames straight from here (the node's handle(), as its poll() would).
  wait_ticks(150);
  g_loop->node().handle(protocol::encode_simple(kNode, protocol::Command::enable));
  wait_ticks(200);
  g_loop->node().handle(protocol::encode_move(kNode, 2000));
  wait_ticks(220);
  Stat write_cost;
  const std::uint32_t taken_before = g_loop->node().counters().configs_taken;
  const std::uint32_t first_tick = g_done;
  for (int w = 0; w < kWrites; ++w) {
    const float fo = (w % 2 == 0) ? 19.0F : 19.5F;
    const std::uint64_t c0 = now_counts();
    const std::uint32_t i0 = g_isr_counts;
    g_loop->node().handle(
        protocol::encode_set_param(kNode, protocol::ParamId::fo_pos, protocol::ParamValue::of_float(fo)));
    const std::uint64_t c1 = now_counts();
    const std::uint32_t isr = g_isr_counts - i0;
    write_cost.add(static_cast<std::uint32_t>(c1 - c0) - isr);
  }
  const std::uint32_t writes_ticks = g_done - first_tick;
  // Frame bursts: 20 bursts of 32 frames (GET_PARAM, each answered, and heartbeats) handled back to back, as a
  // main loop emptying a full receive ring would; the tick's lateness is counted through them too.
  constexpr int kBursts = 20;
  constexpr int kBurstFrames = 32;
  Stat frame_cost;
  for (int b = 0; b < kBursts; ++b) {
    wait_ticks(g_done - base + 1);
    const std::uint64_t c0 = now_counts();
    const std::uint32_t i0 = g_isr_counts;
    for (int f = 0; f < kBurstFrames; ++f) {
      g_loop->node().handle(f % 2 == 0 ? protocol::encode_get_param(kNode, protocol::ParamId::kp)
                                       : protocol::encode_simple(kNode, protocol::Command::host_heartbeat));
    }
    const std::uint64_t c1 = now_counts();
    frame_cost.add((static_cast<std::uint32_t>(c1 - c0) - (g_isr_counts - i0)) / kBurstFrames);
  }
  wait_ticks(g_done - base + 1500);
  g_active = false;
  const auto& t = g_loop->axis().telemetry();
  const std::uint32_t taken = g_loop->node().counters().configs_taken - taken_before;
  Line l;
  l.str("busy writes=").num(kWrites).str(" ticks_during_writes=").num(writes_ticks).str(" configs_taken=").num(taken);
  l.str(" final=").num(t.position_counts).str(" target=").num(t.target_counts);
  l.str(" state=")
      .num(static_cast<int>(g_loop->axis().state()))
      .str(" fault=")
      .num(static_cast<int>(g_loop->axis().fault()));
  l.str(" fo_pos_mN=").num(static_cast<std::int64_t>(g_loop->axis().params().compensator.fo_pos * 1000.0F + 0.5F));
  stm::semihosting::write0(l.end().c_str());
  print_stat("busy", "parameter_write", write_cost);
  print_stat("busy", "burst_frame", frame_cost);
  // Every write taken over (each write takes the main loop many periods, so none replaces an untaken one), the axis
  // where it was sent, no fault.
  const bool ok = taken == static_cast<std::uint32_t>(kWrites) &&
                  g_loop->axis().fault() == firmware::axis::Fault::none && t.position_counts >= 1999 &&
                  t.position_counts <= 2001;
  return ok ? 0 : 1;
}

}  // namespace

int main() {
  const stm::ClockInfo clk = stm::clock_init();
  g_counts_per_instruction = clk.core_hz * 1e-9 * static_cast<double>(1U << AXIS_EMU_ICOUNT_SHIFT);
  {
    Line l;
    l.str("boot clock=").str(stm::to_string(clk.source)).str(" core_hz=").num(clk.core_hz);
    l.str(" icount_shift=").num(AXIS_EMU_ICOUNT_SHIFT).str(" image=can-loop");
    stm::semihosting::write0(l.end().c_str());
  }
  if (!stm::systick_start(clk.core_hz, 1000, on_tick)) stm::semihosting::exit(2);
  int status = phase1();
  if (status == 0) {
    const TickStats& s = g_tick_stats[0];
    print_stat("cost", "isr_controller", s.isr);
    print_stat("cost", "cia402_poll", s.drive_in);
    print_stat("cost", "node_tick", s.node);
    print_stat("cost", "cia402_sync", s.sync_out);
    print_stat("cost", "entry_lateness", s.lateness);
    status = phase2();
    const TickStats& b = g_tick_stats[1];
    print_stat("busy", "isr_controller", b.isr);
    print_stat("busy", "entry_lateness", b.lateness);
  }
  stm::semihosting::exit(status);
}

// The emulator image (QEMU netduinoplus2): the axis against the simulated plant, the tick from the real SysTick
// interrupt at 1 kHz. The interrupt runs axis.tick(); the main loop then advances the plant by one period and
// re-arms the tick. Each scenario (sim_hal/src/emu_cases.cpp) prints the same "case" line as emu-cases-host, plus
// "cost" lines (instructions per tick under -icount) that the comparison leaves out. Exits through semihosting:
// 0, or 1 on an overrun (the plant did not finish a period's integration before the next tick) or a refused case.
#include <cstdint>

#include "hal/stm32/clock_tree.hpp"
#include "hal/stm32/fault.hpp"
#include "hal/stm32/regs.hpp"
#include "hal/stm32/semihosting.hpp"
#include "hal/stm32/systick.hpp"
#include "sim_hal/emu_cases.hpp"

#ifndef AXIS_EMU_ICOUNT_SHIFT
#error "AXIS_EMU_ICOUNT_SHIFT: the -icount shift the image is run with"
#endif

namespace {

namespace stm = hal::stm32;
using sim_hal::emu::Line;

#ifdef AXIS_NUMERIC_FIXED
constexpr bool kImageFixed = true;
#else
constexpr bool kImageFixed = false;
#endif

sim_hal::emu::Runner g_run;
volatile bool g_active = false;             // a case is running: the tick may call the axis
volatile bool g_ready = false;              // the plant has advanced past the last tick: the next tick may run
volatile std::uint32_t g_done = 0;          // ticks that ran the axis
volatile std::uint32_t g_skipped = 0;       // ticks that found the plant not ready: overruns
volatile std::uint32_t g_axis_counts = 0;   // axis.tick() without the time inside the simulated drive
volatile std::uint32_t g_drive_counts = 0;  // the simulated drive's share (read_feedback, command_torque)

inline void barrier() { asm volatile("" ::: "memory"); }

std::uint32_t systick_val() { return stm::systick::VAL(); }

void on_tick() {
  if (!g_active) return;
  if (!g_ready) {
    g_skipped = g_skipped + 1U;
    return;
  }
  g_ready = false;
  barrier();
  const std::uint32_t t0 = stm::systick::VAL();
  g_run.tick();
  const std::uint32_t t1 = stm::systick::VAL();
  barrier();
  // VAL counts down; the tick is far shorter than a period, so no wrap in between.
  const std::uint32_t drive = g_run.take_drive_counts();
  g_drive_counts = drive;
  g_axis_counts = t0 - t1 - drive;
  g_done = g_done + 1U;
}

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

// SysTick counts per instruction: with -icount shift=S one instruction takes 2^S ns at the core clock's counts.
double g_counts_per_instruction = 1.0;

void print_stat(const char* what, const char* name, const Stat& s) {
  Line l;
  l.str("cost ").str(name).str(" ").str(what).str(" instructions min ");
  l.fixed1(s.min / g_counts_per_instruction).str(" mean ").fixed1(s.sum / s.n / g_counts_per_instruction);
  l.str(" max ").fixed1(s.max / g_counts_per_instruction);
  // At one instruction per cycle, the share of the 1 ms period at 168 MHz (instructions, not cycles), in 0.01 %.
  const auto hundredths = static_cast<std::int32_t>(s.sum / s.n / g_counts_per_instruction / 168000.0 * 1e4 + 0.5);
  const char frac[4] = {'.', static_cast<char>('0' + hundredths / 10 % 10), static_cast<char>('0' + hundredths % 10),
                        '\0'};
  l.str(" load_pct ").num(hundredths / 100).str(frac).end();
  stm::semihosting::write0(l.c_str());
}

// The share of the emulated period (SysTick counts) used from the tick's interrupt to the plant's last step.
void print_period(const char* name, const Stat& s) {
  const double period = stm::systick_period_counts();
  Line l;
  l.str("cost ").str(name).str(" period_used_pct mean ").fixed1(s.sum / s.n / period * 100.0);
  l.str(" max ").fixed1(s.max / period * 100.0).end();
  stm::semihosting::write0(l.c_str());
}

}  // namespace

int main() {
  const stm::BootReport boot = stm::take_boot_report();
  const stm::ClockInfo clk = stm::clock_init();
  {
    Line l;
    l.str("boot clock=").str(stm::to_string(clk.source)).str(" core_hz=").num(clk.core_hz);
    l.str(" icount_shift=").num(AXIS_EMU_ICOUNT_SHIFT).str(" numeric=").str(kImageFixed ? "fixed" : "float");
    l.str(" reset_flags=").hex64(boot.rcc_csr).str(boot.watchdog_reset() ? " watchdog_reset" : "");
    stm::semihosting::write0(l.end().c_str());
    if (boot.had_fault()) {
      Line f;
      f.str("boot fault=").str(stm::to_string(boot.fault.kind)).str(" pc=").hex64(boot.fault.pc);
      f.str(" lr=").hex64(boot.fault.lr).str(" cfsr=").hex64(boot.fault.cfsr).str(" hfsr=").hex64(boot.fault.hfsr);
      stm::semihosting::write0(f.end().c_str());
    }
  }
  g_counts_per_instruction = clk.core_hz * 1e-9 * static_cast<double>(1U << AXIS_EMU_ICOUNT_SHIFT);
  if (!stm::systick_start(clk.core_hz, 1000, on_tick)) stm::semihosting::exit(2);

  int status = 0;
  Stat all_isr, all_isr_net, all_axis, all_used;
  for (std::size_t i = 0; i < sim_hal::emu::case_count() && status == 0; ++i) {
    const auto& c = sim_hal::emu::case_at(i);
    if (!g_run.start(c, kImageFixed, systick_val)) status = 1;
    Stat isr, isr_net, axis, drive, used;
    std::uint32_t seen = g_done;
    barrier();
    g_ready = true;
    g_active = status == 0;
    while (g_active) {
      while (g_done == seen && g_skipped == 0) stm::wfi();  // -icount sleep=off: an idle wait costs no host time
      if (g_skipped != 0) {
        status = 1;
        break;
      }
      seen = g_done;
      barrier();
      const stm::SystickSample s = stm::systick_last_sample();
      isr.add(s.entry - s.exit);
      isr_net.add(s.entry - s.exit - g_drive_counts);
      axis.add(g_axis_counts);
      drive.add(g_drive_counts);
      const bool more = g_run.after_tick();
      barrier();
      // How much of the period the tick and the plant's integration took: the margin against an overrun.
      used.add(stm::systick_period_counts() - stm::systick::VAL());
      if (!more) g_active = false;
      g_ready = true;
    }
    stm::semihosting::write0(g_run.summary().c_str());
    if (status != 0) {
      Line l;
      l.str("overrun in ").str(c.name).str(": the plant missed ").num(g_skipped).str(" tick(s)").end();
      stm::semihosting::write0(l.c_str());
      break;
    }
    print_stat("isr", c.name, isr);
    print_stat("axis_tick", c.name, axis);
    print_stat("isr_without_sim_drive", c.name, isr_net);
    print_stat("sim_drive", c.name, drive);
    print_period(c.name, used);
    all_used.n += used.n;
    all_used.sum += used.sum;
    all_used.max = used.max > all_used.max ? used.max : all_used.max;
    all_isr.n += isr.n;
    all_isr.sum += isr.sum;
    all_isr.min = isr.min < all_isr.min ? isr.min : all_isr.min;
    all_isr.max = isr.max > all_isr.max ? isr.max : all_isr.max;
    all_isr_net.n += isr_net.n;
    all_isr_net.sum += isr_net.sum;
    all_isr_net.min = isr_net.min < all_isr_net.min ? isr_net.min : all_isr_net.min;
    all_isr_net.max = isr_net.max > all_isr_net.max ? isr_net.max : all_isr_net.max;
    all_axis.n += axis.n;
    all_axis.sum += axis.sum;
    all_axis.min = axis.min < all_axis.min ? axis.min : all_axis.min;
    all_axis.max = axis.max > all_axis.max ? axis.max : all_axis.max;
  }
  if (status == 0) {
    print_stat("isr", "all", all_isr);
    print_stat("isr_without_sim_drive", "all", all_isr_net);
    print_stat("axis_tick", "all", all_axis);
    print_period("all", all_used);
  }
  stm::semihosting::exit(status);
}

// fuzz_stream: the setpoint stream (firmware/axis/setpoint_stream.hpp) under any sequence of begin, push (any
// fields: any sequence number, position, NaN and infinite velocities), abort and step, feeding a feed-forward axis
// (float or fixed point) against a drive that reports what the input says. Never a crash or UB; the reference
// stays within reach of the setpoints accepted (the cubic between two of them: |offset| < 2^26 counts); a held or
// finished stream does not move; a timeout is reported at most once per hold; the command is finite and within the
// torque limit.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "firmware/axis/axis.hpp"
#include "firmware/axis/setpoint_stream.hpp"
#include "fuzz_input.hpp"

namespace {

using namespace firmware;

class InputDrive final : public hal::Drive {
 public:
  explicit InputDrive(fuzz::Reader& in) noexcept : in_(in) {}
  hal::Feedback read_feedback() noexcept override {
    hal::Feedback f;
    position_ = static_cast<std::int32_t>(static_cast<std::uint32_t>(position_) +
                                          static_cast<std::uint32_t>(static_cast<std::int8_t>(in_.u8())));
    f.position_counts = position_;
    f.valid = true;
    return f;
  }
  void command_torque(float command) noexcept override { command_ = command; }
  [[nodiscard]] float command() const noexcept { return command_; }

 private:
  fuzz::Reader& in_;
  std::int32_t position_ = 0;
  float command_ = 0.0F;
};

template <typename N>
void run(fuzz::Reader& in) {
  InputDrive drive(in);
  axis::BasicAxis<N> a(drive);
  axis::AxisParams p;
  p.feedforward.enabled = true;
  p.feedforward.viscous_Nspm = 1.0F;
  p.feedforward.inertia_kg = 2.0F;
  p.feedforward.sign_source = static_cast<axis::FfSignSource>(in.u8() % 3U);
  p.faults.following_error_limit_counts = 0;  // the reference may be anywhere: the law, not the fault, is tested
  p.faults.max_counts_per_tick = 0;
  FUZZ_CHECK(a.configure(p) == axis::ParamError::ok);
  a.enable();
  axis::SetpointStream<8> s;
  std::int64_t lo = 0, hi = 0;  // the range of accepted setpoints (and the axis's start)
  std::int32_t previous = 0;
  bool still = false;  // the last step's reference was a hold value
  for (int op = 0; op < 400 && !in.empty(); ++op) {
    const std::uint8_t what = in.u8();
    switch (what % 4U) {
      case 0: {
        axis::StreamConfig c;
        c.start_tick = a.telemetry().tick + (in.u8() % 8U);
        c.period_ticks = static_cast<std::int32_t>(in.u8() % 12U);  // 0 is refused
        c.timeout_ticks = static_cast<std::int32_t>(in.u8() % 20U);
        c.first_sequence = in.u16();
        s.begin(c);
        break;
      }
      case 1: {
        axis::StreamSetpoint sp;
        sp.sequence = in.u16();
        sp.position_counts = (what & 0x80U) != 0 ? in.i32() : static_cast<std::int32_t>(in.u16()) - 32768;
        sp.has_velocity = (what & 0x10U) != 0;
        sp.velocity_cps = in.f32();
        sp.has_acceleration = (what & 0x20U) != 0;
        sp.accel_cps2 = in.f32();
        sp.last = (what & 0x40U) != 0;
        if (s.push(sp) == axis::StreamPush::ok) {
          lo = sp.position_counts < lo ? sp.position_counts : lo;
          hi = sp.position_counts > hi ? sp.position_counts : hi;
        }
        break;
      }
      case 2: s.abort(); break;
      default: {
        const axis::StreamState before = s.state();
        const std::size_t free_before = s.free_slots();
        const axis::StreamReference r = s.step(a.telemetry().tick + 1);
        // A reference given by a hold or a finish that was one before this step and took nothing from the ring
        // (within one step a finish can take a new stream, run a one-tick segment and finish again).
        const bool hold_value = (before == axis::StreamState::held || before == axis::StreamState::finished) &&
                                s.state() == before && s.free_slots() == free_before;
        if (r.active) {
          FUZZ_CHECK(r.position_counts >= lo - (std::int64_t{1} << 26) &&
                     r.position_counts <= hi + (std::int64_t{1} << 26));
          FUZZ_CHECK(std::isfinite(r.velocity_cps) && std::isfinite(r.accel_cps2));  // push() takes finite values only
          // Two hold values in a row are the same (the first step of a finish lands on the last setpoint exactly,
          // the cubic's final fraction: not a hold value yet).
          if (still && hold_value) {
            FUZZ_CHECK(r.position_counts == previous);  // holding still
            FUZZ_CHECK(r.velocity_cps == 0.0F && r.accel_cps2 == 0.0F);
          }
          previous = r.position_counts;
          still = hold_value;
          a.set_reference(r.position_counts, r.velocity_cps, r.accel_cps2);
        }
        if (!r.active) still = false;
        if (r.timed_out) a.raise_fault(axis::Fault::host_timeout);
        a.tick();
        const float u = drive.command();
        FUZZ_CHECK(std::isfinite(u) && std::fabs(u) <= p.torque_limit);
        const axis::StreamCounters k = s.counters();
        FUZZ_CHECK(k.timeouts <= k.underruns);  // one timeout per hold at most
        break;
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Reader in(data, size);
  if ((in.u8() & 1U) == 0) {
    run<control::FloatNumeric>(in);
  } else {
    run<control::FixedNumeric>(in);
  }
  return 0;
}

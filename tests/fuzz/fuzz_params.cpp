// fuzz_params: firmware::axis::validate and BasicAxis::prepare (float and fixed point) over AxisParams with arbitrary
// values (any 32 bits as a float: NaN, infinities, denormals, extremes), the feed-forward's too. Never a crash or UB;
// when prepare accepts, the prepared law is finite, and ticks against a drive that reports arbitrary positions give a
// finite command within the torque limit. Each field is either the shipped value or raw input, so that accepted sets
// are common.
#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <type_traits>

#include "firmware/axis/axis.hpp"
#include "firmware/axis/shipped.hpp"
#include "fuzz_input.hpp"

namespace {

using namespace firmware;

// A drive whose feedback comes from the input; it records the last command.
class InputDrive final : public hal::Drive {
 public:
  explicit InputDrive(fuzz::Reader& in) noexcept : in_(in) {}
  hal::Feedback read_feedback() noexcept override {
    hal::Feedback f;
    const std::uint8_t how = in_.u8();
    // Mostly small steps around the last position (a moving axis), sometimes a jump anywhere.
    // (wrapping, as an encoder count would: no signed overflow in the harness itself).
    position_ = (how & 0x80U) != 0
                    ? in_.i32()
                    : static_cast<std::int32_t>(static_cast<std::uint32_t>(position_) +
                                                static_cast<std::uint32_t>(static_cast<std::int8_t>(in_.u8())));
    f.position_counts = position_;
    f.velocity_mps = velocity_ = in_.f32();
    f.velocity_valid = (how & 0x01U) != 0;
    f.valid = (how & 0x7EU) != 0x7EU;  // rarely invalid
    return f;
  }
  void command_torque(float command) noexcept override {
    command_ = command;
    commands_++;
  }
  float command_ = 0.0F;
  float velocity_ = 0.0F;  // the last velocity reported
  int commands_ = 0;

 private:
  fuzz::Reader& in_;
  std::int32_t position_ = 0;
};

// The shipped value, or (when its bit in `mask` is set) arbitrary bits from the input.
struct Filler {
  fuzz::Reader& in;
  std::uint64_t mask;
  int bit = 0;
  float f(float shipped) { return (mask >> (bit++ % 64) & 1U) != 0 ? in.f32() : shipped; }
  int i(int shipped) { return (mask >> (bit++ % 64) & 1U) != 0 ? in.i32() : shipped; }
};

axis::AxisParams params_from(fuzz::Reader& in) {
  axis::AxisParams p = axis::shipped_params(static_cast<control::CompensatorKind>(in.u8() % 5));
  const std::uint64_t mask = static_cast<std::uint64_t>(in.u32()) | static_cast<std::uint64_t>(in.u32()) << 32;
  Filler fill{in, mask};
  p.control_rate_hz = fill.f(p.control_rate_hz);
  p.metres_per_count = fill.f(p.metres_per_count);
  p.gains.kp = fill.f(p.gains.kp);
  p.gains.kd = fill.f(p.gains.kd);
  auto& c = p.compensator;
  if ((mask >> 63 & 1U) != 0) c.kind = static_cast<control::CompensatorKind>(in.u8());  // out of the enum too
  c.conventional_f_pos = fill.f(c.conventional_f_pos);
  c.conventional_f_neg = fill.f(c.conventional_f_neg);
  c.kubo_threshold_mps = fill.f(c.kubo_threshold_mps);
  c.fo_pos = fill.f(c.fo_pos);
  c.fo_neg = fill.f(c.fo_neg);
  c.fu_pos = fill.f(c.fu_pos);
  c.fu_neg = fill.f(c.fu_neg);
  c.breakaway_ramp_Nps = fill.f(c.breakaway_ramp_Nps);
  c.breakaway_margin_N = fill.f(c.breakaway_margin_N);
  c.breakaway_backoff_N = fill.f(c.breakaway_backoff_N);
  c.breakaway_ramp_delayed_Nps = fill.f(c.breakaway_ramp_delayed_Nps);
  c.breakaway_pulsed = (in.u8() & 1U) != 0;
  if ((mask >> 62 & 1U) != 0) p.velocity_source = static_cast<axis::VelocitySource>(in.u8());
  p.velocity.window_ticks = fill.i(p.velocity.window_ticks);
  p.velocity.zero_band_counts = fill.i(p.velocity.zero_band_counts);
  p.velocity_zero_band_mps = fill.f(p.velocity_zero_band_mps);
  p.u_zero_band = fill.f(p.u_zero_band);
  p.target_band_counts = fill.i(p.target_band_counts);
  p.torque_limit = fill.f(p.torque_limit);
  p.plant.J_kg = fill.f(p.plant.J_kg);
  p.plant.B_Nspm = fill.f(p.plant.B_Nspm);
  p.plant.Kt = fill.f(p.plant.Kt);
  // The certificate off lets range-valid but unstable gains through: the tick must still stay bounded.
  p.stability.check = (mask >> 61 & 1U) == 0;
  p.stability.delay_ticks = fill.i(p.stability.delay_ticks);
  p.stability.min_k2 = fill.f(p.stability.min_k2);
  // Appended (9/10), so that the corpus's earlier inputs keep their meaning: the break-away ceiling, the on-line
  // Coulomb bound and the velocity observer.
  c.breakaway_ceiling_ratio = fill.f(c.breakaway_ceiling_ratio);
  if ((mask >> 60 & 1U) != 0) c.coulomb_online = !c.coulomb_online;
  c.coulomb_margin_N = fill.f(c.coulomb_margin_N);
  c.coulomb_rise_N = fill.f(c.coulomb_rise_N);
  p.observer.accel_noise_mps2 = fill.f(p.observer.accel_noise_mps2);
  if ((mask >> 59 & 1U) != 0) p.observer.sign_from_observer = !p.observer.sign_from_observer;
  p.observer.zero_band_mps = fill.f(p.observer.zero_band_mps);
  // Appended (issue 14): the feed-forward.
  if ((mask >> 58 & 1U) != 0) p.feedforward.enabled = true;
  if ((mask >> 57 & 1U) != 0) p.feedforward.sign_source = static_cast<axis::FfSignSource>(in.u8());
  p.feedforward.viscous_Nspm = fill.f(p.feedforward.viscous_Nspm);
  p.feedforward.inertia_kg = fill.f(p.feedforward.inertia_kg);
  // Appended (9/10): the friction table, its geometry and margins from the input, four of its values anywhere.
  if ((mask >> 56 & 1U) != 0) {
    auto& t = p.friction_table;
    t.enabled = true;
    t.start_counts = fill.i(-5000);
    t.cell_counts = fill.i(1000);
    t.cells = fill.i(10);
    t.margin_N = fill.f(t.margin_N);
    t.fu_fraction = fill.f(t.fu_fraction);
    for (std::size_t k = 0; k < t.fs_pos_N.size(); ++k) {
      t.fs_pos_N[k] = t.fs_neg_N[k] = 13.0F;
      t.fc_pos_N[k] = t.fc_neg_N[k] = 10.0F;
    }
    for (int k = 0; k < 4; ++k) {
      const auto node = static_cast<std::size_t>(in.u8() % t.fs_pos_N.size());
      auto* v = std::array<float*, 4>{&t.fs_pos_N[node], &t.fs_neg_N[node], &t.fc_pos_N[node], &t.fc_neg_N[node]}[k];
      *v = in.f32();
    }
  }
  return p;
}

bool finite(float x) { return std::isfinite(x); }
bool finite(control::Torque x) { return std::isfinite(x.to_float()); }
bool finite(control::Gain x) { return std::isfinite(x.to_float()); }
float to_float(float x) { return x; }
float to_float(control::Torque x) { return x.to_float(); }

template <typename N>
void run(const axis::AxisParams& p, axis::ParamError validated, fuzz::Reader& in) {
  InputDrive drive(in);
  axis::BasicAxis<N> ax(drive);
  typename axis::BasicAxis<N>::Prepared prepared;
  const axis::ParamError e = ax.prepare(p, prepared);
  // prepare() is validate() plus, in fixed point only, the range of the scaled values.
  constexpr bool fixed = std::is_same_v<N, control::FixedNumeric>;
  const bool fixed_range = fixed && validated == axis::ParamError::ok && e == axis::ParamError::fixed_range;
  if (e != validated && !fixed_range) {  // which rule, for the report of the violation below
    std::fprintf(stderr, "validate: %d (%s), prepare: %d (%s), delay_ticks %d\n", static_cast<int>(validated),
                 axis::to_string(validated), static_cast<int>(e), axis::to_string(e), p.stability.delay_ticks);
  }
  if (validated != axis::ParamError::ok) FUZZ_CHECK(e == validated);
  if (e != axis::ParamError::ok) {
    FUZZ_CHECK(e == validated || fixed_range);
    return;
  }
  FUZZ_CHECK(validated == axis::ParamError::ok);
  const auto& law = prepared.law;
  FUZZ_CHECK(finite(law.kp_per_count) && finite(law.kd_per_cpw) && finite(law.u_zero_band) &&
             finite(law.torque_limit) && std::isfinite(prepared.cpw_to_mps));
  FUZZ_CHECK(to_float(law.torque_limit) >= 0.0F && to_float(law.torque_limit) <= p.torque_limit * 1.0001F + 1e-4F);
  FUZZ_CHECK(law.neg_torque_limit == -law.torque_limit);
  ax.apply(prepared);
  FUZZ_CHECK(ax.enable());
  const float limit = p.torque_limit * 1.0001F + 1e-4F;  // fixed point: one Q15.16 step of rounding
  bool any_reference = false;
  for (int k = 0; k < 64 && !in.empty(); ++k) {
    const std::uint8_t how = in.u8();
    if ((how & 0x0FU) == 0) ax.set_target_counts(in.i32());
    if ((how & 0x0FU) == 1) {  // a moving reference with any velocity and acceleration (issue 14's set_reference)
      ax.set_reference(in.i32(), in.f32(), in.f32());
      any_reference = true;
    }
    ax.tick();
    const auto& t = ax.telemetry();
    // A non-finite velocity from the drive (VelocitySource::drive; or one beyond float's range in counts per window,
    // found with issue 14's inputs) makes a non-finite law in float: the axis faults
    // with non_finite_output and commands 0 (the drive command is checked below); the telemetry keeps the NaN.
    // So does a reference beyond float's range in the tracking law (a stream never gives one: push() validates).
    const bool nan_fault =
        ax.state() == axis::AxisState::fault && ax.fault() == axis::Fault::non_finite_output &&
        ((!std::isfinite(drive.velocity_ / prepared.cpw_to_mps) && p.velocity_source == axis::VelocitySource::drive) ||
         (any_reference && p.feedforward.enabled));
    if (!nan_fault && !(std::isfinite(t.law.u_c) && std::fabs(t.law.u_c) <= limit)) {  // the figures, for the report
      std::fprintf(stderr, "%s: u %g u_f %g u_c %g, torque limit %g, kp %g kd %g, m/count %g, rate %g, kind %d\n",
                   N::kName, static_cast<double>(t.law.u), static_cast<double>(t.law.u_f),
                   static_cast<double>(t.law.u_c), static_cast<double>(p.torque_limit), static_cast<double>(p.gains.kp),
                   static_cast<double>(p.gains.kd), static_cast<double>(p.metres_per_count),
                   static_cast<double>(p.control_rate_hz), static_cast<int>(p.compensator.kind));
    }
    FUZZ_CHECK(nan_fault || (std::isfinite(t.law.u_c) && std::fabs(t.law.u_c) <= limit));
    FUZZ_CHECK(std::isfinite(drive.command_) && std::fabs(drive.command_) <= limit);
    FUZZ_CHECK(static_cast<std::uint8_t>(ax.state()) <= 4);
    if (ax.state() == axis::AxisState::fault) {
      FUZZ_CHECK(drive.command_ == 0.0F);
      ax.clear_fault();
      (void)ax.enable();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Reader in(data, size);
  const axis::AxisParams p = params_from(in);
  const axis::ParamError e = axis::validate(p);
  // A named error: every value validate() returns has its own text (the wire contract lists them).
  FUZZ_CHECK(std::string_view(axis::to_string(e)) != "unknown error");
  if ((in.u8() & 1U) == 0) {
    run<control::FloatNumeric>(p, e, in);
  } else {
    run<control::FixedNumeric>(p, e, in);
  }
  return 0;
}

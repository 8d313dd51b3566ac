// The velocity observer (firmware/control/velocity_observer.hpp): its configure-time gain against the closed form,
// its tick recursion in float and fixed point, and its parameters' validation. Its loop's certificate:
// tests/firmware/test_stability.cpp ("the velocity observer's loop").
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "firmware/axis/axis.hpp"
#include "firmware/axis/params.hpp"
#include "firmware/control/numeric.hpp"
#include "firmware/control/velocity_observer.hpp"

using namespace firmware::control;
using firmware::axis::AxisParams;
using firmware::axis::ParamError;
using firmware::axis::VelocitySource;

namespace {

template <typename N>
VelocityObserver<N> observer(double lambda) {
  const ObserverGains g = observer_gains(lambda);
  VelocityObserver<N> o;
  o.configure(N::gain(static_cast<float>(g.alpha)), N::gain(static_cast<float>(g.beta)));
  return o;
}

// The shipped tuning's tracking index (1 um/count, 1 kHz).
double shipped_lambda() {
  return tracking_index(static_cast<double>(firmware::axis::VelocityObserverParams{}.accel_noise_mps2), 1e-6, 1000.0);
}

// Ticks until |v_hat - v| <= tol for good on a ramp of v counts per tick (the counts rounded), from rest.
template <typename N>
int ticks_to_converge(double lambda, double v, double tol, int ticks, double start = 0.0) {
  VelocityObserver<N> o = observer<N>(lambda);
  int last_bad = 0;
  for (int k = 0; k < ticks; ++k) {
    const auto c = static_cast<std::int32_t>(std::llround(start + v * k));
    const double e = static_cast<double>(N::to_float(o.update(c))) - v;
    if (std::fabs(e) > tol) last_bad = k + 1;
  }
  return last_bad;
}

}  // namespace

TEST_CASE("observer: the Riccati doubling gives Kalata's closed-form alpha-beta gains", "[observer]") {
  for (double lambda : {1e-4, 1e-3, 1e-2, 0.1, 0.5, 1.0, 3.46, 10.0, 100.0, 1e3}) {
    const ObserverGains g = observer_gains(lambda);
    const ObserverGains k = kalata_gains(lambda);
    INFO("lambda " << lambda << ": alpha " << g.alpha << " / " << k.alpha << ", beta " << g.beta << " / " << k.beta
                   << ", " << g.iterations << " doublings");
    REQUIRE(g.converged);
    CHECK(g.iterations <= 40);
    // The closed form cancels at large lambda (alpha -> 1): a relative tolerance that allows for it.
    CHECK(g.alpha == Approx(k.alpha).epsilon(1e-7));
    CHECK(g.beta == Approx(k.beta).epsilon(1e-6));
    CHECK(g.alpha > 0.0);
    CHECK(g.alpha < 1.0);
    CHECK(g.beta > 0.0);
    CHECK(g.beta < 2.0);
  }
  // Outside the range (or not a number): no gain.
  for (double lambda : {0.0, 5e-5, 2e3, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    CHECK_FALSE(observer_gains(lambda).converged);
  }
  // The tracking index of the SI tuning: sigma_a*T^2/(metres_per_count*sqrt(1/12)).
  CHECK(tracking_index(1.0, 1e-6, 1000.0) == Approx(std::sqrt(12.0)));
  CHECK(tracking_index(0.3, 1e-9, 1e5) == Approx(0.3 * std::sqrt(12.0) * 1e-1));
}

TEST_CASE("observer: alpha = beta = 1 is the one-tick count difference", "[observer]") {
  VelocityObserver<FloatNumeric> o;
  o.configure(1.0F, 1.0F);
  const std::int32_t counts[] = {5, 5, 7, 12, 12, 11, -3, -3, 40};
  std::int32_t prev = counts[0];
  for (std::int32_t c : counts) {
    CHECK(o.update(c) == static_cast<float>(c - prev));
    CHECK(o.delta_counts() == c - prev);  // the one-tick count difference (the sign variant A uses it)
    prev = c;
  }
}

TEST_CASE("observer: converges to a constant velocity ramp within the stated ticks", "[observer]") {
  const double lambda = shipped_lambda();
  // Integer velocities: the counts are exact, the estimate converges to the velocity itself (error <= 1e-3
  // counts/tick within 60 ticks at the shipped tuning, from rest).
  for (double v : {1.0, -3.0, 25.0, 2000.0}) {  // 2000 counts/tick = 2 m/s at 1 um/count and 1 kHz
    INFO("v = " << v << " counts/tick");
    CHECK(ticks_to_converge<FloatNumeric>(lambda, v, 1e-3 * std::max(1.0, std::fabs(v) / 100.0), 400) <= 60);
    CHECK(ticks_to_converge<FixedNumeric>(lambda, v, 1e-3 * std::max(1.0, std::fabs(v) / 100.0), 400) <= 60);
  }
  // A fraction of a count per tick: the counts are quantised and the estimate ripples. After 60 ticks it stays
  // within 1.3 counts/tick of the velocity at the shipped tuning (fast: the count difference's error is up to 1),
  // within 0.25 at a tracking index of 0.3 (smooth, but the certificate refuses that lag with the paper's gains).
  for (double v : {0.37, -0.5, 3.3, 0.05}) {
    INFO("v = " << v << " counts/tick");
    CHECK(ticks_to_converge<FloatNumeric>(lambda, v, 1.3, 2000) <= 60);
    CHECK(ticks_to_converge<FixedNumeric>(lambda, v, 1.3, 2000) <= 60);
    CHECK(ticks_to_converge<FloatNumeric>(0.3, v, 0.25, 2000) <= 60);
    CHECK(ticks_to_converge<FixedNumeric>(0.3, v, 0.25, 2000) <= 60);
  }
  // Near the count's ends the state stays relative to the last count: no loss of precision, no overflow.
  CHECK(ticks_to_converge<FloatNumeric>(lambda, 7.0, 1e-3, 400, 2147483647.0 - 400.0 * 7.0) <= 60);
  CHECK(ticks_to_converge<FixedNumeric>(lambda, -7.0, 1e-3, 400, -2147483647.0 + 400.0 * 7.0) <= 60);
}

TEST_CASE("observer: float and fixed point agree within 1e-3 counts per tick", "[observer]") {
  for (double lambda : {1e-3, shipped_lambda(), 100.0}) {
    VelocityObserver<FloatNumeric> f = observer<FloatNumeric>(lambda);
    VelocityObserver<FixedNumeric> x = observer<FixedNumeric>(lambda);
    double worst = 0.0;
    for (int k = 0; k < 20000; ++k) {
      // A motion with stops, reversals and stick-slip-like hops: 300 counts of a sine plus a slow drift.
      const double pos = 300.0 * std::sin(k * 0.003) + 0.02 * k + ((k / 97) % 3 == 0 ? 2.0 : 0.0);
      const auto c = static_cast<std::int32_t>(std::llround(pos));
      const float vf = f.update(c);
      const float vx = x.update(c).to_float();
      worst = std::max(worst, std::fabs(static_cast<double>(vf) - static_cast<double>(vx)));
    }
    INFO("lambda " << lambda << ": worst |float - fixed| = " << worst);
    CHECK(worst < 1e-3);
  }
}

TEST_CASE("observer: the parameters' validation", "[observer][params]") {
  AxisParams p;
  REQUIRE(validate(p) == ParamError::ok);  // the shipped tuning is valid with the count difference selected
  p.velocity_source = VelocitySource::observer;
  CHECK(validate(p) == ParamError::ok);  // ... and with the observer: the certificate passes
  for (float bad :
       {0.0F, -1.0F, 2e6F, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    p.observer.accel_noise_mps2 = bad;
    CHECK(validate(p) == ParamError::velocity_observer);
    p.velocity_source = VelocitySource::encoder_difference;  // the field's own range holds whatever the source
    CHECK(validate(p) == ParamError::velocity_observer);
    p.velocity_source = VelocitySource::observer;
  }
  // The tracking index's range, with the observer selected: 1e-5 m/s^2 is 3.5e-5 at 1 um and 1 kHz (below 1e-4);
  // 500 m/s^2 is 1732 (above 1e3). With the count difference selected they are not used, and pass.
  for (float out : {1e-5F, 500.0F}) {
    p.observer.accel_noise_mps2 = out;
    CHECK(validate(p) == ParamError::velocity_observer);
    p.velocity_source = VelocitySource::encoder_difference;
    CHECK(validate(p) == ParamError::ok);
    p.velocity_source = VelocitySource::observer;
  }
  p.observer.accel_noise_mps2 = 2.0F;
  for (float bad : {-1e-6F, 2e6F, std::numeric_limits<float>::quiet_NaN()}) {
    p.observer.zero_band_mps = bad;
    CHECK(validate(p) == ParamError::velocity_observer);
  }
  p.observer.zero_band_mps = 0.0F;
  CHECK(validate(p) == ParamError::ok);
  // A slow observer is in range, but its lag makes the paper's loop unstable: the certificate refuses it.
  p.observer.accel_noise_mps2 = 1e-3F;
  CHECK(validate(p) == ParamError::sampled_unstable);
  // The value is on the wire (ERROR rejected's detail): appended after encoder_glitch_limit.
  CHECK(static_cast<int>(ParamError::velocity_observer) == 22);
  CHECK(static_cast<int>(VelocitySource::observer) == 2);
  CHECK(std::string(to_string(ParamError::velocity_observer)).find("observer") != std::string::npos);
}

namespace {

// A drive that reports the counts it is given, and keeps the last command.
struct ScriptedDrive final : hal::Drive {
  std::int32_t counts = 0;
  float command = 0.0F;
  hal::Feedback read_feedback() noexcept override {
    hal::Feedback fb;
    fb.valid = true;
    fb.position_counts = counts;
    return fb;
  }
  void command_torque(float c) noexcept override { command = c; }
};

}  // namespace

TEST_CASE("observer in the axis: with the count difference's sign its v = 0 is a zero velocity for the PD too",
          "[observer][axis]") {
  for (bool own_sign : {false, true}) {
    ScriptedDrive drive;
    firmware::axis::BasicAxis<FloatNumeric> axis(drive);
    AxisParams p;
    p.velocity_source = VelocitySource::observer;
    p.observer.sign_from_observer = own_sign;
    REQUIRE(axis.configure(p) == ParamError::ok);
    REQUIRE(axis.enable());
    axis.set_target_counts(0);
    // 50 ticks at 3 counts per tick, then the count stands still.
    for (int k = 0; k < 50; ++k) {
      drive.counts = 3 * k;
      axis.tick();
    }
    CHECK(axis.telemetry().velocity_mps == Approx(3e-3).epsilon(1e-3));  // 3 counts/tick = 3 mm/s
    CHECK(axis.telemetry().v_sign == 1);
    axis.tick();  // the first tick without a count change
    INFO("own sign " << own_sign << ": v " << axis.telemetry().velocity_mps << " m/s, sign "
                     << axis.telemetry().v_sign);
    if (own_sign) {
      // The observer's estimate is not 0 when the count stops: at the shipped tuning (beta = 1.19 > 1) it swings
      // past zero at once, to -0.57 mm/s, outside the 0.25 mm/s band: the sign flips (docs/compensation.md, B).
      CHECK(axis.telemetry().velocity_mps < -2.5e-4F);
      CHECK(axis.telemetry().v_sign == -1);
    } else {
      CHECK(axis.telemetry().velocity_mps == 0.0F);
      CHECK(axis.telemetry().v_sign == 0);
      // The PD is Kp*e alone, as with the count difference: e = -147 counts.
      CHECK(axis.telemetry().law.u == Approx(-147.0 * 2.825e4 * 1e-6).epsilon(1e-5));
    }
  }
}

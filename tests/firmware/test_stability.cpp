// The stability certificate (firmware/stability/stability.hpp): Eq. (7) and the circle criterion, the sampled loop's
// limits against a time-domain simulation of the loop on a linear mass-damper (tests/fakes), and the refusal through
// validate() and Axis::configure. Expected values are computed here independently of the library. That axis-sim's
// settings are certified: tests/test_stability_sim.cpp.
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <deque>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "fake_drive.hpp"
#include "firmware/axis/axis.hpp"
#include "firmware/stability/stability.hpp"

using firmware::axis::AxisParams;
using firmware::axis::ParamError;
namespace st = firmware::stability;

namespace {

struct NullDrive final : hal::Drive {
  hal::Feedback read_feedback() noexcept override { return {}; }
  void command_torque(float) noexcept override {}
};

st::LoopModel paper(int window = 1, int delay = 0) {
  st::LoopModel m;
  m.velocity_window = window;
  m.delay_ticks = delay;
  return m;
}

// The sampled linear loop in the time domain, on a mass-damper without friction (its closed-form solution over a
// held command, not the library's discretisation): PD on the true position, the backward difference over N ticks (or
// the plant's velocity), u_n = k*u applied d ticks late. Returns max |y| over the last 200 ticks relative to the start.
double simulate(const st::LoopModel& m, double k, int ticks) {
  fakes::MassDamper plant;
  plant.J_kg = m.J_kg;
  plant.B_Nspm = m.B_Nspm;
  plant.Kt = m.Kt;
  const double y0 = 1e-3, T = 1.0 / m.control_rate_hz;
  plant.reset(y0);
  std::deque<double> past(static_cast<std::size_t>(m.velocity_window), y0);  // y_{k-N} .. y_{k-1}
  std::deque<double> pending(static_cast<std::size_t>(m.delay_ticks), 0.0);  // commands not yet applied
  double late = 0.0;
  double obs_x = 0.0, obs_v = 0.0;
  for (int i = 0; i < ticks; ++i) {
    const double y = plant.x_m;
    if (std::fabs(y) > 1.0) return std::fabs(y) / y0;  // clearly growing
    double v = m.measured_velocity ? plant.v_mps : (y - past.front()) / (m.velocity_window * T);
    if (m.observer) {  // predict + correct, in metres and metres per tick (velocity_observer.hpp's recursion)
      if (i == 0) obs_x = y;
      const double r = y - (obs_x + obs_v);
      obs_x += obs_v + m.observer_alpha * r;
      obs_v += m.observer_beta * r;
      v = obs_v / T;
    }
    past.pop_front();
    past.push_back(y);
    pending.push_back(k * (-m.Kp * y - m.Kd * v));
    const double applied = pending.front();
    pending.pop_front();
    plant.advance(applied, T);
    if (i >= ticks - 200) late = std::max(late, std::fabs(y));
  }
  return late / y0;
}

// The plant's ZOH transfer y/u_n from partial fractions (B > 0): P(s)/s = (Kt/B)*(1/s^2 - (J/B)/s + (J/B)/(s + B/J)),
// so P(z) = (Kt/B)*(T/(z - 1) - J/B + (J/B)*(z - 1)/(z - p)). A derivation apart from the library's b1, b0.
std::complex<double> loop_by_partial_fractions(const st::LoopModel& m, double theta, double* rel_error = nullptr) {
  // Long double, and the cancellation bound: the three terms cancel to |P| ~ T^2/J at high frequencies.
  using ld = long double;
  const ld T = 1.0L / m.control_rate_hz, p = std::exp(-ld(m.B_Nspm) / m.J_kg * T), r = ld(m.J_kg) / m.B_Nspm;
  const std::complex<ld> z = std::polar(ld(1), ld(theta));
  const auto t1 = T / (z - ld(1)), t3 = r * (z - ld(1)) / (z - p);
  const auto P = ld(m.Kt) / m.B_Nspm * (t1 - r + t3);
  if (rel_error) {
    const ld terms = std::abs(t1) + r + std::abs(t3);
    *rel_error = static_cast<double>(64 * std::numeric_limits<ld>::epsilon() * terms * m.Kt / m.B_Nspm / std::abs(P));
  }
  const ld a = m.observer_alpha, b = m.observer_beta;
  const auto C = m.observer
                     ? ld(m.Kp) + ld(m.Kd) * b * z * (z - ld(1)) / (T * (z * z - (ld(2) - a - b) * z + ld(1) - a))
                     : ld(m.Kp) + ld(m.Kd) * (ld(1) - std::pow(z, -m.velocity_window)) / (m.velocity_window * T);
  const auto Pv = ld(m.Kt) / m.B_Nspm * (ld(1) - p) / (z - p);  // the drive's velocity: v_{k+1} = p*v_k + ...
  const auto L = (m.measured_velocity ? ld(m.Kp) * P + ld(m.Kd) * Pv : C * P) * std::pow(z, -m.delay_ticks);
  return {static_cast<double>(L.real()), static_cast<double>(L.imag())};
}

struct Brute {
  double k_limit = std::numeric_limits<double>::infinity();
  double k2 = std::numeric_limits<double>::infinity();
};

// k_limit and k2 from a dense uniform grid (no refinement), straight from the definitions.
Brute brute_force(const st::LoopModel& m, int points) {
  Brute b;
  std::complex<double> prev;
  for (int i = 1; i <= points; ++i) {
    const double theta = 3.141592653589793 * i / points;
    const auto l = loop_by_partial_fractions(m, theta);
    const bool crossed = i > 1 && (prev.imag() < 0.0) != (l.imag() < 0.0);
    // Re L where Im L = 0, interpolated linearly between the two grid points (at z = -1, L is real).
    const double re =
        i == points ? l.real() : prev.real() + (l.real() - prev.real()) * prev.imag() / (prev.imag() - l.imag());
    if ((crossed || i == points) && re < 0.0 && -1.0 / re > 1.0) b.k_limit = std::min(b.k_limit, -1.0 / re);
    // Re{(1 + k2*L)/(1 + L)} > 0, by bisection on k2 at this point (the library uses the closed form).
    auto ok = [&](double k2) { return ((1.0 + k2 * l) / (1.0 + l)).real() > 0.0; };
    if (!ok(1e9)) {
      double lo = 1.0, hi = 1e9;
      for (int n = 0; n < 48; ++n) (ok(std::sqrt(lo * hi)) ? lo : hi) = std::sqrt(lo * hi);
      b.k2 = std::min(b.k2, lo);
    }
    prev = l;
  }
  return b;
}

}  // namespace

TEST_CASE("stability: the paper's gains pass, Eq. (7) to four digits", "[stability]") {
  const double J = 2.0, B = 1.0, Kt = 1.0, Kp = 2.825e4, Kd = 474.0;
  const double eq7 = (J * Kp - B * Kd) / (Kt * Kd * Kd);  // 56026 / 224676
  REQUIRE(eq7 == Approx(0.24936).margin(5e-6));
  const AxisParams p;  // the firmware's defaults: the paper's plant and gains, 1 kHz, N = 1, d = 0
  const st::StabilityReport r = st::analyse(p);
  CHECK(std::round(r.eq7 * 1e4) == std::round(eq7 * 1e4));
  CHECK(r.eq7 == Approx(eq7).epsilon(1e-12));
  CHECK(r.margin_inf == Approx(1.0 - eq7).epsilon(1e-12));
  CHECK(r.continuous_stable);
  CHECK(r.sampled_stable);
  CHECK(r.verdict == ParamError::ok);
  CHECK(firmware::axis::validate(p) == ParamError::ok);
  // paper-notes: "unstable above about k = 7.9 ... k2 about 5.5" (N = 1, d = 0).
  CHECK(r.k_limit == Approx(7.953).margin(5e-3));
  CHECK(r.k2 == Approx(5.534).margin(5e-3));
  CHECK(r.k2 < r.k_limit);
}

TEST_CASE("stability: the margin 1 + Re(1/G(jw)) falls to 1 - Eq. (7) as w -> inf", "[stability]") {
  for (const auto& [Kp, Kd] : {std::pair{2.825e4, 474.0}, std::pair{1e4, 100.0}, std::pair{5e4, 200.0}}) {
    st::LoopModel m;
    m.Kp = Kp, m.Kd = Kd;
    const double eq7 = (m.J_kg * Kp - m.B_Nspm * Kd) / (m.Kt * Kd * Kd);
    CHECK(st::eq7_value(m) == Approx(eq7).epsilon(1e-12));
    double prev = 2.0;
    for (double w = 1e-2; w <= 1e8; w *= 1.5) {
      const double margin = st::circle_margin(m, w);
      // paper-notes' closed form, and monotone: its infimum is the limit w -> inf.
      const double closed = 1.0 - (m.J_kg * Kp - m.B_Nspm * Kd) * w * w / (m.Kt * (Kp * Kp + Kd * Kd * w * w));
      CHECK(margin == Approx(closed).margin(1e-9));
      CHECK(margin <= prev + 1e-12);
      CHECK(margin >= 1.0 - eq7 - 1e-12);
      prev = margin;
    }
    CHECK(st::circle_margin(m, 1e8) == Approx(1.0 - eq7).margin(1e-6));
  }
}

TEST_CASE("stability: gains violating Eq. (7) are refused, the previous gains stay", "[stability]") {
  NullDrive d;
  firmware::axis::Axis axis(d);
  AxisParams good;
  good.gains = {2.0e4F, 400.0F};
  REQUIRE(axis.configure(good) == ParamError::ok);
  for (float kd : {237.0F, 150.0F, 60.0F}) {
    AxisParams bad = good;
    bad.gains = {2.825e4F, kd};
    const double eq7 = (2.0 * 2.825e4 - 1.0 * kd) / (1.0 * kd * kd);
    REQUIRE(eq7 > 1.0);
    CHECK(firmware::axis::validate(bad) == ParamError::eq7_violated);
    CHECK(axis.configure(bad) == ParamError::eq7_violated);
    CHECK(axis.params().gains.kp == good.gains.kp);
    CHECK(axis.params().gains.kd == good.gains.kd);
    // The report names the condition and its value.
    char text[512];
    st::format(st::analyse(bad), text, sizeof text);
    const std::string s = text;
    CHECK(s.find("Eq. (7)") != std::string::npos);
    CHECK(s.find("VIOLATED") != std::string::npos);
    char value[32];
    std::snprintf(value, sizeof value, "%.4g", eq7);
    CHECK(s.find(value) != std::string::npos);
  }
  // Just inside Eq. (7): accepted.
  AxisParams edge = good;
  edge.gains = {2.825e4F, 238.0F};
  CHECK(st::analyse(edge).eq7 < 1.0);
  CHECK(axis.configure(edge) == ParamError::ok);
}

TEST_CASE("stability: Eq. (7) holds but the sampled loop is unstable at 1 kHz: refused", "[stability]") {
  NullDrive d;
  firmware::axis::Axis axis(d);
  AxisParams p;
  p.gains = {2.825e4F, 5000.0F};  // a large Kd makes Eq. (7) easy (0.0021) and the 1 kHz loop unstable
  const st::StabilityReport r = st::analyse(p);
  CHECK(r.eq7 <= 1.0);
  CHECK_FALSE(r.sampled_stable);
  CHECK(axis.configure(p) == ParamError::sampled_unstable);
  CHECK(axis.params().gains.kd == 474.0F);
  // The same gains at 10 kHz are fine.
  p.control_rate_hz = 10000.0F;
  CHECK(axis.configure(p) == ParamError::ok);
  // Kp = 0 leaves the integrator uncontrolled (a root at z = 1): unstable though Eq. (7) holds.
  p.gains.kp = 0.0F;
  CHECK(axis.configure(p) == ParamError::sampled_unstable);
  // Time domain agrees: the 1 kHz loop with Kd = 5000 grows.
  st::LoopModel m = paper();
  m.Kd = 5000.0;
  CHECK(simulate(m, 1.0, 4000) > 1e2);
}

TEST_CASE("stability: the sampled loop's gain limit agrees with a time-domain simulation", "[stability]") {
  for (int window : {1, 3}) {
    for (int delay : {0, 1, 2}) {
      const st::LoopModel m = paper(window, delay);
      const st::StabilityReport r = st::analyse(m, 1.0);
      INFO("N = " << window << ", d = " << delay << ": k_limit = " << r.k_limit);
      REQUIRE(r.sampled_stable);
      REQUIRE(std::isfinite(r.k_limit));
      CHECK(simulate(m, 0.98 * r.k_limit, 4000) < 1e-2);  // decays
      CHECK(simulate(m, 1.02 * r.k_limit, 4000) > 1e2);   // grows
      CHECK(st::sampled_stable(st::discretise(m), r.k_limit * (1.0 - 1e-6)));
      CHECK_FALSE(st::sampled_stable(st::discretise(m), r.k_limit * (1.0 + 1e-6)));
    }
  }
  // The drive's velocity (axis-sim's ideal sensor) at 100 kHz: the loop of the paper's setting.
  st::LoopModel m = paper();
  m.measured_velocity = true;
  m.control_rate_hz = 1e5;
  const st::StabilityReport r = st::analyse(m, 1.0);
  CHECK(simulate(m, 0.98 * r.k_limit, 20000) < 1e-1);
  CHECK(simulate(m, 1.02 * r.k_limit, 20000) > 1e1);
}

TEST_CASE("stability: the velocity observer's loop agrees with a time-domain simulation", "[stability][observer]") {
  // Tracking indices from the near count difference (1e3) to a slow observer (1e-3): the certificate's k = 1
  // verdict and its gain limit against the loop simulated with the observer's own recursion.
  int stable = 0, unstable = 0;
  for (double lambda : {1e3, 10.0, 1.0, 0.3, 0.1, 0.03, 1e-3}) {
    for (int delay : {0, 1}) {
      st::LoopModel m = paper(1, delay);
      const auto g = firmware::control::observer_gains(lambda);
      REQUIRE(g.converged);
      m.observer = true;
      m.observer_alpha = g.alpha;
      m.observer_beta = g.beta;
      const st::StabilityReport r = st::analyse(m, 1.0);
      INFO("lambda = " << lambda << ", d = " << delay << ": alpha " << g.alpha << ", beta " << g.beta << ", stable "
                       << r.sampled_stable << ", k_limit = " << r.k_limit);
      if (!r.sampled_stable) {
        ++unstable;
        CHECK(simulate(m, 1.0, 20000) > 1e2);  // grows
        continue;
      }
      ++stable;
      CHECK(simulate(m, 1.0, 20000) < 1e-2);
      REQUIRE(std::isfinite(r.k_limit));
      CHECK(simulate(m, 0.97 * r.k_limit, 20000) < 1e-1);  // decays
      CHECK(simulate(m, 1.03 * r.k_limit, 20000) > 1e1);   // grows
      CHECK(st::sampled_stable(st::discretise(m), r.k_limit * (1.0 - 1e-6)));
      CHECK_FALSE(st::sampled_stable(st::discretise(m), r.k_limit * (1.0 + 1e-6)));
      // The sweep's limits against the dense brute-force search on the independent transfer function.
      const Brute b = brute_force(m, 20000);
      CHECK(r.k_limit == Approx(b.k_limit).epsilon(1e-3));
      CHECK(r.k2 == Approx(std::min(b.k2, b.k_limit)).epsilon(1e-3));
    }
  }
  CHECK(stable >= 6);
  CHECK(unstable >= 1);  // the slow observer's lag destabilises the paper's PD: the certificate refuses it
}

TEST_CASE("stability: the frequency sweep agrees with a dense brute-force search", "[stability]") {
  std::vector<st::LoopModel> models;
  for (int window : {1, 2, 4, 8, 31}) {
    for (int delay : {0, 1, 3}) models.push_back(paper(window, delay));
  }
  for (double rate : {1e4, 1e5, 1e6}) {
    for (bool drive : {false, true}) {
      for (int delay : {0, 1}) {
        st::LoopModel m = paper(drive ? 1 : 2, delay);
        m.control_rate_hz = rate, m.measured_velocity = drive;
        models.push_back(m);
      }
    }
  }
  st::LoopModel slow = paper(1, 0);  // other gains: a slow, heavily damped loop
  slow.Kp = 500.0, slow.Kd = 300.0, slow.B_Nspm = 20.0;
  models.push_back(slow);
  for (const st::LoopModel& m : models) {
    INFO("N = " << m.velocity_window << ", d = " << m.delay_ticks << ", " << m.control_rate_hz << " Hz, "
                << (m.measured_velocity ? "drive" : "encoder") << " velocity");
    const st::SampledLoop s = st::discretise(m);
    for (double theta : {1e-4, 0.01, 0.3, 1.0, 2.0, 3.14}) {
      double rel = 0.0;
      const auto a = st::loop_response(s, theta), b = loop_by_partial_fractions(m, theta, &rel);
      INFO("theta " << theta << ": the reference's own error bound " << rel << ", error "
                    << std::abs(a - b) / std::abs(b));
      CHECK(std::abs(a - b) <= (1e-10 + rel) * std::abs(b));
    }
    const st::StabilityReport r = st::analyse(m, 1.0);
    if (!r.sampled_stable) continue;  // e.g. N = 31 at 1 kHz
    const Brute b = brute_force(m, 20000);
    CHECK(r.k_limit == Approx(b.k_limit).epsilon(1e-4));
    CHECK(r.k2 == Approx(b.k2).epsilon(1e-4));
    CHECK(r.k2 <= b.k2 * (1.0 + 1e-9));  // the refined minimum is never above the grid's
  }
}

TEST_CASE("stability: random plants, gains, rates, windows and delays against the brute-force search", "[stability]") {
  std::mt19937 gen(7);
  auto log_uniform = [&](double lo, double hi) {
    return std::exp(std::uniform_real_distribution<double>(std::log(lo), std::log(hi))(gen));
  };
  int stable = 0;
  for (int n = 0; n < 30; ++n) {
    st::LoopModel m;
    m.J_kg = log_uniform(0.01, 100.0), m.B_Nspm = log_uniform(0.01, 100.0), m.Kt = log_uniform(0.1, 10.0);
    m.control_rate_hz = log_uniform(200.0, 1e5);
    const double crossover = log_uniform(1.0, 0.5 * m.control_rate_hz);  // rad/s
    m.Kd = crossover * m.J_kg / m.Kt, m.Kp = m.Kd * crossover * log_uniform(0.02, 2.0);
    m.velocity_window = std::uniform_int_distribution<int>(1, 31)(gen);
    m.delay_ticks = std::uniform_int_distribution<int>(0, 8)(gen);
    m.measured_velocity = n % 4 == 0;
    const st::StabilityReport r = st::analyse(m, 1.0);
    if (!r.sampled_stable) continue;
    ++stable;
    const Brute b = brute_force(m, 20000);
    INFO("N " << m.velocity_window << ", d " << m.delay_ticks << ", " << m.control_rate_hz << " Hz, Kp " << m.Kp
              << ", Kd " << m.Kd << ", J " << m.J_kg << ", B " << m.B_Nspm << ", Kt " << m.Kt);
    CHECK(r.k_limit == Approx(b.k_limit).epsilon(1e-3));
    CHECK(r.k2 == Approx(std::min(b.k2, b.k_limit)).epsilon(1e-3));
  }
  CHECK(stable >= 15);
}

TEST_CASE("stability: one tick of delay lowers the limits", "[stability]") {
  const st::StabilityReport r0 = st::analyse(paper(1, 0), 2.0), r1 = st::analyse(paper(1, 1), 2.0);
  // paper-notes: about 7.9 and 3.2 for k, about 5.5 and 2.7 for k2.
  CHECK(r1.k_limit == Approx(3.212).margin(5e-3));
  CHECK(r1.k2 == Approx(2.743).margin(5e-3));
  CHECK(r1.k_limit < r0.k_limit);
  CHECK(r1.k2 < r0.k2);
  CHECK(r1.verdict == ParamError::ok);  // 2.74 >= the default minimum 2
  double prev_k = r0.k_limit, prev_k2 = r0.k2;
  for (int delay = 1; delay <= 3; ++delay) {
    const st::StabilityReport r = st::analyse(paper(1, delay), 2.0);
    CHECK(r.k_limit < prev_k);
    CHECK(r.k2 < prev_k2);
    prev_k = r.k_limit, prev_k2 = r.k2;
  }
  // Through the parameters: d = 1 with a required k2 of 3 is refused.
  AxisParams p;
  p.stability.delay_ticks = 1;
  CHECK(firmware::axis::validate(p) == ParamError::ok);
  p.stability.min_k2 = 3.0F;
  CHECK(firmware::axis::validate(p) == ParamError::sector_too_small);
  p.stability.check = false;  // experiments: the certificate is skipped, the range checks are not
  CHECK(firmware::axis::validate(p) == ParamError::ok);
  p.stability.delay_ticks = 9;
  CHECK(firmware::axis::validate(p) == ParamError::stability_settings);
}

TEST_CASE("stability: Schur-Cohn test on polynomials with known roots", "[stability]") {
  auto poly = [](std::vector<std::complex<double>> roots) {
    std::vector<std::complex<double>> c{1.0};
    for (auto r : roots) {
      std::vector<std::complex<double>> n(c.size() + 1, 0.0);
      for (std::size_t i = 0; i < c.size(); ++i) n[i + 1] += c[i], n[i] -= r * c[i];
      c = n;
    }
    std::vector<double> re;
    for (auto x : c) re.push_back(x.real());
    return re;
  };
  const auto ring = [](double r, double a) {
    return std::vector<std::complex<double>>{std::polar(r, a), std::polar(r, -a)};
  };
  auto stable = [&](std::vector<std::complex<double>> roots) {
    const auto c = poly(roots);
    return st::schur_stable(c.data(), static_cast<int>(c.size()) - 1);
  };
  CHECK(stable({0.5, -0.9, 0.999}));
  CHECK_FALSE(stable({0.5, -0.9, 1.001}));
  CHECK_FALSE(stable({0.5, -1.0001}));
  auto r = ring(0.9999, 0.3);
  r.push_back(0.2);
  CHECK(stable(r));
  r = ring(1.0001, 2.0);
  r.push_back(-0.2);
  CHECK_FALSE(stable(r));
}

TEST_CASE("stability: range checks come first, and the report fits any buffer", "[stability]") {
  AxisParams p;
  p.plant.J_kg = 0.0F;
  CHECK(firmware::axis::validate(p) == ParamError::plant_model);
  p = AxisParams{};
  p.gains.kd = 100.0F;    // violates Eq. (7) ...
  p.torque_limit = 0.0F;  // ... but the range error is reported
  CHECK(firmware::axis::validate(p) == ParamError::torque_limit);
  p.torque_limit = 100.0F;
  CHECK(firmware::axis::validate(p) == ParamError::eq7_violated);
  for (ParamError e : {ParamError::eq7_violated, ParamError::sampled_unstable, ParamError::sector_too_small,
                       ParamError::plant_model, ParamError::stability_settings}) {
    CHECK(std::string(firmware::axis::to_string(e)).size() > 20);
  }
  const st::StabilityReport r = st::analyse(AxisParams{});
  char big[1024];
  const std::size_t n = st::format(r, big, sizeof big);
  REQUIRE(n < sizeof big);
  CHECK(std::string(big).size() == n);
  CHECK(std::string(big).find("7.953") != std::string::npos);
  CHECK(std::string(big).find("5.534") != std::string::npos);
  char small[16];
  CHECK(st::format(r, small, sizeof small) == n);
  CHECK(std::string(small) == std::string(big).substr(0, 15));
  CHECK(st::format(r, nullptr, 0) == n);
  // Issue 7/10: a subnormal figure made 10^e underflow to 0 and the digit loop overflow (UB under UBSan).
  st::StabilityReport tiny = r;
  tiny.eq7 = 4.9406564584124654e-324;  // the smallest subnormal
  tiny.margin_inf = 2.5e-310;
  tiny.k2 = 1e-305;
  char t[1024];
  REQUIRE(st::format(tiny, t, sizeof t) < sizeof t);
  CHECK(std::string(t).find("= 4.941e-324") != std::string::npos);
  CHECK(std::string(t).find("= 2.5e-310") != std::string::npos);
  CHECK(std::string(t).find("[1, 1e-305]") != std::string::npos);
}

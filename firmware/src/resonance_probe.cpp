#include "firmware/axis/resonance_probe.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <complex>

#include "firmware/axis/ident_regression.hpp"

namespace firmware::axis {
namespace {

constexpr float kTwoPi = 6.2831853F;

}  // namespace

bool ResonanceProbe::configure(float tone_N, float base_hz, float min_hz, float max_hz, float rate_hz) noexcept {
  *this = ResonanceProbe{};
  if (!(tone_N > 0.0F) || !(base_hz > 0.0F) || !(rate_hz > 0.0F) || !(min_hz >= base_hz) || !(max_hz > min_hz) ||
      !(max_hz < 0.5F * rate_hz) || !std::isfinite(tone_N) || !std::isfinite(rate_hz)) {
    return false;
  }
  const float ticks = rate_hz / base_hz;
  if (std::fabs(ticks - std::nearbyint(ticks)) > 1e-3F || ticks > 100000.0F) return false;
  period_ticks_ = static_cast<std::uint32_t>(std::nearbyint(ticks));
  const int m_lo = static_cast<int>(std::ceil(min_hz / base_hz - 1e-3F));
  const int m_hi = static_cast<int>(std::floor(max_hz / base_hz + 1e-3F));
  if (m_hi - m_lo + 1 < 4) return false;
  // Log-spaced harmonics, each once: dense where the band is low, as a resonance's width is a fraction of it.
  int last = 0;
  for (int i = 0; i < kTones; ++i) {
    const float r = static_cast<float>(i) / static_cast<float>(kTones - 1);
    const int m = static_cast<int>(
        std::nearbyint(static_cast<float>(m_lo) * std::pow(static_cast<float>(m_hi) / static_cast<float>(m_lo), r)));
    if (m <= last) continue;
    last = m;
    omega_T_[static_cast<std::size_t>(tones_)] = kTwoPi * static_cast<float>(m) / static_cast<float>(period_ticks_);
    ++tones_;
  }
  if (tones_ < 4) return false;
  for (int i = 0; i < tones_; ++i) {  // Schroeder: phi_i = -pi i (i - 1) / K
    const auto k = static_cast<std::size_t>(i);
    phase_[k] = -0.5F * kTwoPi * static_cast<float>(i * (i - 1) % (2 * tones_)) / static_cast<float>(tones_);
    gain_[k] = omega_T_[k] / omega_T_[0];
    rot_re_[k] = std::cos(omega_T_[k]);
    rot_im_[k] = std::sin(omega_T_[k]);
    ex_re_[k] = std::cos(phase_[k]);
    ex_im_[k] = std::sin(phase_[k]);
  }
  discard_period();
  amplitude_N_ = next_amplitude_N_ = tone_N_ = tone_N;
  dt_s_ = 1.0F / rate_hz;
  min_hz_ = min_hz;
  max_hz_ = max_hz;
  return true;
}

float ResonanceProbe::excitation() noexcept {
  if (tones_ == 0) return 0.0F;
  float u = 0.0F;
  // ex_ holds exp(j (omega T clock + phase)) for this tick's clock; then both move on to the next tick.
  clock_ = clock_ + 1 < period_ticks_ ? clock_ + 1 : 0;  // the next tick's
  for (int i = 0; i < tones_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    // Amplitude rising with the frequency (gain_): the same velocity amplitude from every tone, so that the fast ones
    // still move the encoder and the slow ones do not stop the mass.
    u += gain_[k] * ex_im_[k];
    if (clock_ == 0) {  // the next tick starts a period: its exact phase
      ex_re_[k] = std::cos(phase_[k]);
      ex_im_[k] = std::sin(phase_[k]);
    } else {
      const float re = ex_re_[k] * rot_re_[k] - ex_im_[k] * rot_im_[k];
      ex_im_[k] = ex_re_[k] * rot_im_[k] + ex_im_[k] * rot_re_[k];
      ex_re_[k] = re;
    }
  }
  const float out = amplitude_N_ * u;
  if (clock_ == 0) amplitude_N_ = next_amplitude_N_;  // a new level only where a period begins
  return out;
}

void ResonanceProbe::lower_level() noexcept {
  const float lowest = kMinLevel * tone_N_;
  next_amplitude_N_ = next_amplitude_N_ * kLevelStep > lowest ? next_amplitude_N_ * kLevelStep : lowest;
}

void ResonanceProbe::sample(float force_N, std::int32_t displacement_counts, int delay_ticks) noexcept {
  if (tones_ == 0) return;
  // A period starts where the multisine's does (the force of clock 0), so that the periods' transforms share one
  // phase and add up coherently.
  const auto d_ticks = static_cast<std::uint32_t>(delay_ticks < 0 ? 0 : delay_ticks) % period_ticks_;
  if (n_ == 0 && (clock_ + 2 * period_ticks_ - 1 - d_ticks) % period_ticks_ != 0) return;
  const auto d = static_cast<float>(displacement_counts);
  for (int i = 0; i < tones_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    f_re_[k] += force_N * lk_re_[k];
    f_im_[k] += force_N * lk_im_[k];
    d_re_[k] += d * lk_re_[k];
    d_im_[k] += d * lk_im_[k];
    // lk *= exp(-j omega T)
    const float re = lk_re_[k] * rot_re_[k] + lk_im_[k] * rot_im_[k];
    lk_im_[k] = lk_im_[k] * rot_re_[k] - lk_re_[k] * rot_im_[k];
    lk_re_[k] = re;
  }
  if (++n_ == period_ticks_) {
    fit_period();
    discard_period();
  }
}

void ResonanceProbe::discard_period() noexcept {
  n_ = 0;
  lk_re_.fill(1.0F);
  lk_im_.fill(0.0F);
  f_re_.fill(0.0F);
  f_im_.fill(0.0F);
  d_re_.fill(0.0F);
  d_im_.fill(0.0F);
}

namespace {

using C = std::complex<double>;
using Tones = std::array<float, ResonanceProbe::kTones>;

// The mode from the transforms at the tones: true with its frequency and damping ratio when one is found in
// [min_hz, max_hz].
bool fit_mode(const Tones& d_re, const Tones& d_im, const Tones& f_re, const Tones& f_im, const Tones& omega_T,
              int tones, double dt_s, double min_hz, double max_hz, double& hz, double& zeta) noexcept {
  constexpr int K = ResonanceProbe::kTones;
  // The accelerance at each tone: the sums pair the displacement of tick n with the force of tick n - 1, which is
  // z^-1 times the force's own transform, so A = H (z - 1)^2 = D (z - 1) / F_sampled (resonance_probe.hpp).
  std::array<C, K> A{};
  std::array<C, K> z{};
  double scale = 0.0;
  for (int i = 0; i < tones; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const C f(static_cast<double>(f_re[k]), static_cast<double>(f_im[k]));
    if (std::abs(f) == 0.0) return false;
    z[k] = std::polar(1.0, static_cast<double>(omega_T[k]));
    A[k] = C(static_cast<double>(d_re[k]), static_cast<double>(d_im[k])) * (z[k] - 1.0) / f;
    scale += std::abs(A[k]);
  }
  scale /= tones;
  if (!(scale > 0.0) || !std::isfinite(scale)) return false;
  // Levy: N(z) - A (z^2 + a1 z + a0) = 0, unknowns n0..n3, a0, a1; real and imaginary parts as rows.
  Eigen::Matrix<double, 2 * K, 6> M = Eigen::Matrix<double, 2 * K, 6>::Zero();
  Eigen::Matrix<double, 2 * K, 1> y = Eigen::Matrix<double, 2 * K, 1>::Zero();
  for (int i = 0; i < tones; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const C a = A[k] / scale;
    const C row[6] = {1.0, z[k], z[k] * z[k], z[k] * z[k] * z[k], -a, -a * z[k]};
    const C rhs = a * z[k] * z[k];
    for (int j = 0; j < 6; ++j) {
      M(2 * i, j) = row[j].real();
      M(2 * i + 1, j) = row[j].imag();
    }
    y(2 * i) = rhs.real();
    y(2 * i + 1) = rhs.imag();
  }
  const Eigen::Matrix<double, 6, 1> theta = M.colPivHouseholderQr().solve(y);
  if (!theta.allFinite()) return false;
  // A mode only if it explains the response: without it (a0 = a1 = 0: the denominator z^2, the rigid axis's
  // accelerance T^2 (z + 1) / 2J being a polynomial) the same equations must leave ten times the residual. A rigid
  // axis fits the mode's two extra coefficients to noise (any common factor of N and the denominator does), and
  // they gain it little; a mode in the band gains orders of magnitude.
  const Eigen::Matrix<double, 2 * K, 4> M0 = M.leftCols<4>();
  const Eigen::Matrix<double, 4, 1> rigid = M0.colPivHouseholderQr().solve(y);
  const double rss_rigid = (M0 * rigid - y).squaredNorm();
  const double rss_mode = (M * theta - y).squaredNorm();
  if (!(rss_mode < 0.1 * rss_rigid)) return false;
  // Sanathanan-Koerner: Levy's equations weigh each tone by |Q(z)|, most where the response is least (far from the
  // mode) and least at the mode itself; dividing by the last iteration's |Q| turns that into the output error's
  // weighting. Three passes.
  Eigen::Matrix<double, 6, 1> th = theta;
  for (int pass = 0; pass < 3; ++pass) {
    Eigen::Matrix<double, 2 * K, 6> Mw = M;
    Eigen::Matrix<double, 2 * K, 1> yw = y;
    for (int i = 0; i < tones; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double q = std::abs(th(4) + z[k] * (th(5) + z[k]));
      if (!(q > 0.0)) return false;
      Mw.row(2 * i) /= q;
      Mw.row(2 * i + 1) /= q;
      yw(2 * i) /= q;
      yw(2 * i + 1) /= q;
    }
    const Eigen::Matrix<double, 6, 1> next = Mw.colPivHouseholderQr().solve(yw);
    if (!next.allFinite()) break;
    th = next;
  }
  const double a0 = th(4);
  const double a1 = th(5);
  const double disc = 0.25 * a1 * a1 - a0;
  if (!(disc < 0.0) || !(a0 > 0.0)) return false;  // real poles: no mode
  const C s = std::log(C(-0.5 * a1, std::sqrt(-disc))) / dt_s;
  const double w = std::abs(s);
  hz = w / (2.0 * 3.14159265358979323846);
  zeta = -s.real() / w;
  return hz >= min_hz && hz <= max_hz && zeta > -0.1 && zeta < 1.0;
}

}  // namespace

void ResonanceProbe::fit_period() noexcept {
  if (periods_ >= kMaxPeriods) return;
  ++periods_;
  for (int i = 0; i < tones_; ++i) {  // the pooled transforms: the estimate
    const auto k = static_cast<std::size_t>(i);
    pd_re_[k] += d_re_[k];
    pd_im_[k] += d_im_[k];
    pf_re_[k] += f_re_[k];
    pf_im_[k] += f_im_[k];
  }
  double hz = 0.0;
  double zeta = 0.0;
  if (!fit_mode(d_re_, d_im_, f_re_, f_im_, omega_T_, tones_, static_cast<double>(dt_s_), static_cast<double>(min_hz_),
                static_cast<double>(max_hz_), hz, zeta)) {
    return;
  }
  freq_[static_cast<std::size_t>(found_)] = static_cast<float>(hz);
  zeta_[static_cast<std::size_t>(found_)] = static_cast<float>(zeta);
  ++found_;
}

ResonanceProbe::Result ResonanceProbe::result() const noexcept {
  Result r;
  r.periods = static_cast<std::uint8_t>(periods_);
  r.found_in = static_cast<std::uint8_t>(found_);
  if (found_ < 3 || 2 * found_ <= periods_) return r;
  // The estimate from all periods' transforms pooled (a single fit at their summed signal); its interval from the
  // spread of the periods' own fits, Student's t over them.
  double hz = 0.0;
  double zeta = 0.0;
  if (!fit_mode(pd_re_, pd_im_, pf_re_, pf_im_, omega_T_, tones_, static_cast<double>(dt_s_),
                static_cast<double>(min_hz_), static_cast<double>(max_hz_), hz, zeta)) {
    return r;
  }
  const auto half_width = [&](const std::array<float, kMaxPeriods>& x) {
    return static_cast<float>(mean_t95(x.data(), found_).half_width);
  };
  r.frequency_Hz = static_cast<float>(hz);
  r.damping_ratio = static_cast<float>(zeta);
  r.frequency_ci_Hz = half_width(freq_);
  r.damping_ci = half_width(zeta_);
  r.found = true;
  return r;
}

}  // namespace firmware::axis

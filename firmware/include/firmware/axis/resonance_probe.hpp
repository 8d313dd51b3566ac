// The identification's resonance probe: a multisine force on top of the velocity loop while the axis slides at a
// constant speed (friction then only a constant force), the frequency response from the force to the encoder by
// lock-in over whole periods of the multisine, and per period a fit of the sampled plant's resonance.
//
// The drive holds the force over each tick (zero-order hold), so the sampled plant from force to position is
// H(z) = N(z) / ((z - 1)^2 (z^2 + a1 z + a0)) for a two-mass axis (the double integrator and the free-free mode; the
// damping's pole e^(-B T / J) is taken as 1, a 1e-5 error at the tones). Per period the accelerance
// A(z) = H(z) (z - 1)^2 at the tones is fitted by Levy's linear least squares, N(z_i) - A_i (z_i^2 + a1 z_i + a0) = 0
// with N of degree 3, and the mode's poles z = exp(s T) give the resonance frequency |s| and damping -Re(s) / |s|
// exactly for the sampled plant (no continuous approximation). The result is the fit of the periods' transforms
// summed, with Student's t over the spread of the periods' own fits. A rigid axis has no mode in the band: the
// periods find none.
//
// Bounded work per tick: two complex rotations per tone (the excitation's and the lock-in's oscillators, reset every
// period so that they do not drift); in the tick that ends a period five QR solves of 32 x 6 (the fit, the test
// without the mode, three reweighted passes), not yet timed on the target. No heap; Eigen only in the .cpp.
#pragma once

#include <array>
#include <cstdint>

namespace firmware::axis {

class ResonanceProbe {
 public:
  static constexpr int kTones = 32;
  static constexpr int kMaxPeriods = 24;

  // Tones at harmonics of base_hz from min_hz to max_hz (log-spaced, at most kTones), the lowest of amplitude tone_N
  // and each other in proportion to its frequency (the same velocity amplitude), with Schroeder phases (a low crest
  // factor). False if the rate is not a whole multiple of base_hz, the band holds fewer
  // than 4 harmonics, or max_hz reaches the Nyquist frequency.
  bool configure(float tone_N, float base_hz, float min_hz, float max_hz, float rate_hz) noexcept;

  // The excitation force for the next tick (advances the multisine's own clock).
  float excitation() noexcept;
  // One tick of the lock-in, before this tick's excitation(): the force that acted over the last tick (sent
  // delay_ticks before it) and the displacement it produced (counts). A period complete, it is fitted.
  void sample(float force_N, std::int32_t displacement_counts, int delay_ticks) noexcept;
  // Drops a period begun but not complete (the segment ended, or the axis stuck).
  void discard_period() noexcept;
  // The multisine at kLevelStep of its amplitude from the next period on (the periods' transforms are ratios of
  // displacement to force, so periods at different levels add up), down to kMinLevel of the configured one.
  void lower_level() noexcept;
  [[nodiscard]] bool period_open() const noexcept { return n_ > 0; }
  static constexpr float kLevelStep = 0.7F;
  static constexpr float kMinLevel = 0.1F;
  [[nodiscard]] float level() const noexcept { return next_amplitude_N_ / (tone_N_ > 0.0F ? tone_N_ : 1.0F); }

  struct Result {
    bool found = false;         // at least 3 periods found a mode inside the band, and most of them did
    float frequency_Hz = 0.0F;  // the mode's undamped frequency
    float frequency_ci_Hz = 0.0F;
    float damping_ratio = 0.0F;
    float damping_ci = 0.0F;
    std::uint8_t periods = 0;   // periods fitted
    std::uint8_t found_in = 0;  // of them, with a mode in the band
  };
  [[nodiscard]] Result result() const noexcept;

 private:
  std::array<float, kTones> omega_T_{};  // rad per tick
  std::array<float, kTones> phase_{};
  std::array<float, kTones> gain_{};               // tone amplitude / tone_N
  std::array<float, kTones> rot_re_{}, rot_im_{};  // exp(j omega T)
  std::array<float, kTones> ex_re_{}, ex_im_{};    // exp(j (omega T clock + phase))
  std::array<float, kTones> lk_re_{}, lk_im_{};    // exp(-j omega T n)
  int tones_ = 0;
  float amplitude_N_ = 0.0F;       // this period's
  float next_amplitude_N_ = 0.0F;  // from the next period on
  float tone_N_ = 0.0F;            // as configured
  std::uint32_t period_ticks_ = 0;
  float dt_s_ = 0.0F;
  float min_hz_ = 0.0F;
  float max_hz_ = 0.0F;
  std::uint32_t clock_ = 0;  // the multisine's ticks, modulo period_ticks_
  // The period in progress: sum of force and displacement times exp(-j omega n T).
  std::uint32_t n_ = 0;
  std::array<float, kTones> f_re_{}, f_im_{}, d_re_{}, d_im_{};
  std::array<float, kTones> pf_re_{}, pf_im_{}, pd_re_{}, pd_im_{};  // summed over the periods
  std::array<float, kMaxPeriods> freq_{};
  std::array<float, kMaxPeriods> zeta_{};
  int periods_ = 0;
  int found_ = 0;
  void fit_period() noexcept;
};

}  // namespace firmware::axis

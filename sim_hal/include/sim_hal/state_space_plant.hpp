// A chain of NB masses on Eigen: NB = 1 is the rigid Eq. (22), NB = 2 the two-mass plant (body 0 the motor, body 1 the
// load, joined by a spring k and a damper c). State [x_0, v_0, x_1, v_1]; each body has its own friction contact.
//
// The linear part is advanced exactly by the hold of the matrix exponential (zoh.hpp), for every stick mode (a stuck
// body's rows of A and B are zero: the model reduces and the body is held), precomputed per mode for the internal step
// and for its halvings. Between events the net non-spring force on each body (command, disturbances, friction,
// cogging) is held: exactly where it is constant (friction on the flat part of its curve, no ripple or cogging), and
// elsewhere as a quadratic in time through its values at the step's start, middle and end, iterated to convergence
// (collocation at the Lobatto points: fourth order, like the rigid Plant's RK4), on steps halved until the Stribeck
// curve (or the cogging) is resolved. Events (a sliding body's velocity reaching zero, a stuck body's holding force
// leaving its break-away band) are located inside the step by root finding on the exact solution, so that they are not
// snapped to a step.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "sim_hal/axis_plant.hpp"
#include "sim_hal/disturbance.hpp"
#include "sim_hal/friction_curve.hpp"
#include "sim_hal/zoh.hpp"

namespace sim_hal {

template <int NB>
class StateSpacePlant final : public AxisPlant {
 public:
  static_assert(NB == 1 || NB == 2);
  static constexpr int N = 2 * NB;
  static constexpr int kModes = 1 << NB;  // bit i set: body i stuck
  static constexpr int kLevels = 17;      // the internal step halved up to 15 times, and the half of that
  static constexpr int kFinest = kLevels - 2;
  using State = Eigen::Matrix<double, N, 1>;
  using Input = Eigen::Matrix<double, NB, 1>;
  using MatA = Eigen::Matrix<double, N, N>;
  using MatB = Eigen::Matrix<double, N, NB>;

  struct Body {
    double mass_kg = 1.0;
    double damping_Nspm = 0.0;  // viscous, to ground
    FrictionParams friction{};
  };
  struct Params {
    std::array<Body, NB> bodies{};
    double k_Npm = 0.0;   // NB == 2: the transmission
    double c_Nspm = 0.0;  // NB == 2
    double Kt = 1.0;      // force on body 0 per command unit
    bool friction_enabled = true;
    int encoder_body = 0;
    DisturbanceParams disturbances{};
    double step_s = 1e-4;
  };

  explicit StateSpacePlant(const Params& p);

  void reset(double position_m) override;
  void advance(double command, double duration_s) override;
  [[nodiscard]] PlantState sensed() const override { return body_state(p_.encoder_body); }
  [[nodiscard]] PlantState motor() const override { return body_state(0); }
  [[nodiscard]] PlantState body_state(int body) const;
  [[nodiscard]] bool at_rest() const override { return mask_ == kModes - 1; }
  [[nodiscard]] double total_mass_kg() const override;
  [[nodiscard]] double sliding_friction_N(int direction, double speed_mps) const override;
  [[nodiscard]] double breakaway_N(int direction) const override;
  [[nodiscard]] std::uint64_t stick_count() const override { return sticks_; }
  [[nodiscard]] std::uint64_t reversal_count() const override { return reversals_; }

  [[nodiscard]] double time_s() const { return t_s_; }
  [[nodiscard]] const State& state() const { return x_; }
  [[nodiscard]] double position_m(int body) const { return x_(2 * body); }
  [[nodiscard]] double velocity_mps(int body) const { return x_(2 * body + 1); }
  [[nodiscard]] bool stuck(int body) const { return (mask_ >> body & 1) != 0; }
  // The continuous-time model without friction: dx/dt = A x + B w, w the net external force on each body.
  [[nodiscard]] const MatA& a_matrix() const { return a_; }
  [[nodiscard]] const MatB& b_matrix() const { return b_; }
  // Events located since construction or reset (for tests).
  [[nodiscard]] std::uint64_t event_count() const { return events_; }

 private:
  struct Table {
    Hold<N, NB> hold;
    bool valid = false;
  };
  // The net force on each body over a step as a polynomial in the time s since its start: w0 + w1 s + w2 s^2 / 2.
  struct Poly {
    Input w0 = Input::Zero();
    Input w1 = Input::Zero();
    Input w2 = Input::Zero();
  };

  Params p_;
  std::array<FrictionCurve, NB> curves_{};
  Disturbance dist_;
  MatA a_ = MatA::Zero();
  MatB b_ = MatB::Zero();
  std::array<MatA, kModes> a_mode_{};
  std::array<MatB, kModes> b_mode_{};
  // tables_[mode][level]: the hold over step_eff_ / 2^level.
  std::array<std::array<Table, kLevels>, kModes> tables_{};
  double step_eff_ = 0.0;

  State x_ = State::Zero();
  double t_s_ = 0.0;
  int mask_ = 0;
  std::array<int, NB> dir_{};         // sliding direction of each body (+1/-1), last one while stuck
  std::array<int, NB> last_dir_{};    // for reversal counting, 0 before the first motion
  Input external_N_ = Input::Zero();  // this tick's command and disturbance forces
  bool constant_inputs_ = true;       // no cogging and no ripple or time variation of any contact
  bool time_varying_ = false;         // a contact's friction varies in time
  std::uint64_t sticks_ = 0;
  std::uint64_t reversals_ = 0;
  std::uint64_t events_ = 0;

  void set_step(double step_s);
  const Hold<N, NB>& table(int mode, int level);
  [[nodiscard]] Input inputs(const State& x, double t_s) const;
  [[nodiscard]] double holding_force_N(int body, const State& x) const;
  [[nodiscard]] bool all_flat(const State& x) const;
  [[nodiscard]] double step_limit_s(const State& x, const Input& w) const;
  [[nodiscard]] State solve(const Hold<N, NB>& h, const State& x0, const Poly& w) const;
  double take_step(const Hold<N, NB>& h, const Hold<N, NB>* half, double tau_s, const Input& w0, bool& rejected,
                   bool allow_reject);
  double locate(int body, bool stuck_event, const State& x0, const Poly& w, double tau_s, double t0_s,
                State& x_event) const;
  void handle_event(int body, bool stuck_event, double t_s);
  [[nodiscard]] int breakaway_direction(int body, const State& x, double t_s) const;
};

extern template class StateSpacePlant<1>;
extern template class StateSpacePlant<2>;

// The state-space parameters make_axis_plant() builds: the rigid plant as one body, and the two-mass plant (k and c
// derived from the resonance where it is given so).
StateSpacePlant<1>::Params rigid_state_space_params(const PlantParams& plant, const PlantModelParams& model);
StateSpacePlant<2>::Params two_mass_state_space_params(const PlantParams& plant, const PlantModelParams& model);

}  // namespace sim_hal

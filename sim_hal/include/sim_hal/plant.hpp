// The paper's plant, Eq. (22) with the corrected A (J*dv/dt = Kt*u_n - B*v - friction), with stick-slip friction:
// the Stribeck curve while sliding and true sticking (v == 0 exactly) at rest, with separate values per direction,
// optional position-dependent ripple and slow time variation. Double precision: this is the simulator, not firmware.
#pragma once

#include <cstdint>

namespace sim_hal {

struct FrictionParams {
  double fs_pos_N = 13.0;  // static (break-away) friction, motion in +x
  double fs_neg_N = 13.0;  // static (break-away) friction, motion in -x (a magnitude)
  double fc_pos_N = 10.0;  // Coulomb friction, motion in +x
  double fc_neg_N = 10.0;  // Coulomb friction, motion in -x (a magnitude)
  double stribeck_velocity_mps = 1e-3;
  // Position-dependent friction: every force above is scaled by (1 + position_ripple * sin(2*pi*x/position_period_m)).
  double position_ripple = 0.0;
  double position_period_m = 1e-3;
  // Slowly time-varying friction: scaled by (1 + time_variation * sin(2*pi*t/time_period_s)).
  double time_variation = 0.0;
  double time_period_s = 10.0;
};

struct PlantParams {
  double J_kg = 2.0;
  double B_Nspm = 1.0;  // viscous damping, N/(m/s) = kg/s
  double Kt = 1.0;      // force per command unit, N per unit
  FrictionParams friction;
  bool friction_enabled = true;  // false: the "exact compensation" oracle of Table 2 (the plant sees u_n = u)
  // Largest internal integration step. Results must not depend on it (tests/test_plant.cpp,
  // tests/test_closed_loop_step.cpp).
  double max_step_s = 2e-5;
};

enum class Motion : std::uint8_t { stuck, sliding_pos, sliding_neg };

struct PlantState {
  double t_s = 0.0;
  double x_m = 0.0;
  double v_mps = 0.0;  // exactly 0.0 while stuck
  Motion motion = Motion::stuck;
};

class Plant {
 public:
  explicit Plant(const PlantParams& params);

  // Back to rest at x_m, time 0.
  void reset(double x_m = 0.0);
  // Advances by duration_s with the command held constant (zero-order hold): applied force Kt * command.
  // Stick/slip transitions inside the interval are located exactly (zero crossing of v), not at step boundaries.
  void advance(double command, double duration_s);

  [[nodiscard]] const PlantState& state() const { return state_; }
  [[nodiscard]] const PlantParams& params() const { return params_; }
  // The friction force acting on the mass now (N, signed, opposing motion): -sgn(v)*F(v) while sliding; while stuck,
  // the static force that holds the mass against the last applied force (bounded by the break-away force).
  [[nodiscard]] double friction_force_N() const { return friction_now_N_; }
  // The sliding friction magnitude F(|v|) for a direction (+1 or -1) at the current position and time: what an ideal
  // compensator would add (used by the exact-compensation oracle for reporting).
  [[nodiscard]] double sliding_friction_N(int direction, double speed_mps) const;
  // Break-away force magnitude for a direction (+1 or -1) at the current position and time.
  [[nodiscard]] double breakaway_N(int direction) const;
  // Counters for tests and metrics: transitions into sticking, and velocity reversals (sliding one way, then the
  // other).
  [[nodiscard]] std::uint64_t stick_count() const { return stick_count_; }
  [[nodiscard]] std::uint64_t reversal_count() const { return reversal_count_; }

 private:
  PlantParams params_;
  PlantState state_;
  double friction_now_N_ = 0.0;
  std::uint64_t stick_count_ = 0;
  std::uint64_t reversal_count_ = 0;
  int last_direction_ = 0;  // sign of the last sliding motion, for reversal counting

  // Derived from params_ once in the constructor so the per-tick path has no divisions or parameter checks.
  // Index 0: motion in +x, index 1: motion in -x.
  double inv_J_ = 0.0;
  double inv_vs_ = 0.0;
  double stribeck_vs_ = 0.0;  // vs, 0 if not positive
  double inv_max_step_ = 0.0;
  double fs_[2] = {0.0, 0.0};
  double fc_[2] = {0.0, 0.0};
  double stribeck_dF_[2] = {0.0, 0.0};        // fs - fc
  double coulomb_above_mps_[2] = {0.0, 0.0};  // speed above which F(v) == fc to double precision
  double pos_ripple_ = 0.0;
  double pos_wavenumber_ = 0.0;  // 2*pi / position_period_m
  double time_variation_ = 0.0;
  double time_omega_ = 0.0;  // 2*pi / time_period_s
  bool constant_scale_ = true;

  [[nodiscard]] double scale(double x_m, double t_s) const;
  [[nodiscard]] double time_scale(double t_s) const;
  [[nodiscard]] double accel(double dir, double force_N, double t_s, double x_m, double v_mps) const;
  void rk4(double dir, double force_N, double t_s, double tau_s, double x_m, double v_mps, double a1, double& x1,
           double& v1) const;
  void coulomb_step(double dir, double force_N, double tau_s, double x_m, double v_mps, double& x1, double& v1) const;
  [[nodiscard]] double coulomb_time_to_floor(double dir, double force_N, double v_mps) const;
  [[nodiscard]] double find_breakaway(double force_N, double x_m, double t_from, double t_to) const;
  [[nodiscard]] double locate_stop(double dir, double force_N, double t_s, double x_m, double v_mps, double a1,
                                   double tau_s, double x_tau, double f_tau, double& x_stop) const;
  void slide(double force_N, double t_end, double& t_s, double& x_m, double& v_mps, Motion& motion, int& events);
  void advance_frictionless(double force_N, double duration_s);
  void update_friction_now(double force_N);
};

}  // namespace sim_hal

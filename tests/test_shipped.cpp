// The shipped parameter set (firmware) and axis-sim's defaults are one configuration: axisd runs the first, the
// benchmarks the second.
#include <catch2/catch.hpp>
#include <cstring>

#include "firmware/axis/shipped.hpp"
#include "sim_config.hpp"

using firmware::control::CompensatorKind;

TEST_CASE("shipped: the firmware's shipped set equals axis-sim's defaults, for every compensator", "[shipped]") {
  for (const char* name : {"none", "conventional", "kubo", "proposed", "proposed-sampled"}) {
    INFO(name);
    CompensatorKind k{};
    REQUIRE(firmware::axis::compensator_from_name(name, k));
    CHECK(std::strcmp(firmware::axis::compensator_name(k), name) == 0);
    axis_sim::SimConfig sc;
    sc.compensator = name;
    const auto a = axis_sim::to_axis_params(sc);
    const auto s = firmware::axis::shipped_params(k);
    CHECK(a.control_rate_hz == s.control_rate_hz);
    CHECK(a.metres_per_count == s.metres_per_count);
    CHECK(a.gains.kp == s.gains.kp);
    CHECK(a.gains.kd == s.gains.kd);
    CHECK(a.torque_limit == s.torque_limit);
    CHECK(a.compensator.kind == s.compensator.kind);
    CHECK(a.compensator.conventional_f_pos == s.compensator.conventional_f_pos);
    CHECK(a.compensator.conventional_f_neg == s.compensator.conventional_f_neg);
    CHECK(a.compensator.kubo_threshold_mps == s.compensator.kubo_threshold_mps);
    CHECK(a.compensator.fo_pos == s.compensator.fo_pos);
    CHECK(a.compensator.fo_neg == s.compensator.fo_neg);
    CHECK(a.compensator.fu_pos == s.compensator.fu_pos);
    CHECK(a.compensator.fu_neg == s.compensator.fu_neg);
    CHECK(a.compensator.breakaway_ramp_Nps == s.compensator.breakaway_ramp_Nps);
    CHECK(a.compensator.breakaway_ramp_delayed_Nps == s.compensator.breakaway_ramp_delayed_Nps);
    CHECK(a.compensator.breakaway_margin_N == s.compensator.breakaway_margin_N);
    CHECK(a.compensator.breakaway_backoff_N == s.compensator.breakaway_backoff_N);
    CHECK(a.compensator.breakaway_pulsed == s.compensator.breakaway_pulsed);
    CHECK(a.compensator.breakaway_ceiling_ratio == s.compensator.breakaway_ceiling_ratio);
    CHECK(a.velocity_source == s.velocity_source);
    CHECK(a.velocity.window_ticks == s.velocity.window_ticks);
    CHECK(a.velocity.zero_band_counts == s.velocity.zero_band_counts);
    CHECK(a.u_zero_band == s.u_zero_band);
    CHECK(a.target_band_counts == s.target_band_counts);
    CHECK(a.plant.J_kg == s.plant.J_kg);
    CHECK(a.plant.B_Nspm == s.plant.B_Nspm);
    CHECK(a.plant.Kt == s.plant.Kt);
    CHECK(a.stability.check == s.stability.check);
    CHECK(a.stability.delay_ticks == s.stability.delay_ticks);
    CHECK(a.stability.min_k2 == s.stability.min_k2);
    CHECK(a.faults.following_error_limit_counts == s.faults.following_error_limit_counts);
    CHECK(a.faults.following_error_time_ms == s.faults.following_error_time_ms);
    CHECK(a.faults.stall_time_ms == s.faults.stall_time_ms);
    CHECK(a.faults.max_counts_per_tick == s.faults.max_counts_per_tick);
    CHECK(firmware::axis::validate(s) == firmware::axis::ParamError::ok);
  }
  CompensatorKind k{};
  CHECK_FALSE(firmware::axis::compensator_from_name("proposed sampled", k));
  CHECK_FALSE(firmware::axis::compensator_from_name(nullptr, k));
}

// The CAN path in the MCU's order (firmware::node::ControllerRunner: the drive bus's frames, the node's tick, then
// SYNC; the main loop's frames after), heap-free, as the emulator image runs it (tools/axis_image/can_loop): the
// drive boots, the axis waits for its first sample instead of faulting, enables, follows the moves and ends where
// it was sent. The image's results must equal these (ctest can_emu_matches_host).
#include <catch2/catch.hpp>
#include <optional>

#include "can_loop.hpp"

TEST_CASE("can loop: the MCU's tick order boots the CiA 402 drive and follows every move", "[can_loop]") {
  static std::optional<axis_image::CanLoop> loop;
  REQUIRE(axis_image::can_loop_case_count() >= 2);
  for (std::size_t i = 0; i < axis_image::can_loop_case_count(); ++i) {
    const auto& c = axis_image::can_loop_case_at(i);
    INFO(c.name);
    loop.emplace();
    REQUIRE(loop->start(c));
    std::int32_t last_move = 0;
    bool disabled_at_end = false;
    for (std::size_t s = 0; s < c.steps; ++s) {
      if (c.script[s].kind == axis_image::ScriptStep::Kind::move) last_move = c.script[s].value;
      disabled_at_end = c.script[s].kind == axis_image::ScriptStep::Kind::disable;
    }
    do {
      loop->tick();
      loop->drive();
      // Never a fault, from the boot on (the first operational tick reads before its first SYNC).
      REQUIRE(loop->axis().fault() == firmware::axis::Fault::none);
    } while (loop->host());
    const auto& r = loop->result();
    CHECK(r.boot_ticks > 0);
    CHECK(r.boot_ticks < 200);
    CHECK(r.errors == 0);
    CHECK(r.final_counts >= last_move - 1);
    CHECK(r.final_counts <= last_move + 1);
    CHECK(r.state == static_cast<std::uint8_t>(disabled_at_end ? firmware::axis::AxisState::disabled
                                                               : firmware::axis::AxisState::enabled));
  }
}

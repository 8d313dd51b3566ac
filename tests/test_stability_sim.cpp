// The firmware's stability certificate (firmware/stability/) for the settings axis-sim runs (its configuration is a
// tool's, so this lives beside the simulator's tests; the certificate itself: tests/firmware/test_stability.cpp).
#include <catch2/catch.hpp>
#include <utility>

#include "firmware/stability/stability.hpp"
#include "sim_config.hpp"

using firmware::axis::AxisParams;
using firmware::axis::ParamError;
namespace st = firmware::stability;

TEST_CASE("stability: the axis-sim settings are certified", "[stability]") {
  // `axis-sim paper` and `sweep`: the paper's gains at 1 kHz with the encoder, and at 100 kHz (and 10 kHz) with
  // the ideal sensor, whose velocity comes from the drive.
  for (const auto& [sensor, rate] : {std::pair{"encoder", 1000.0}, std::pair{"ideal", 1e5}, std::pair{"ideal", 1e4}}) {
    axis_sim::SimConfig c;
    c.sensor = sensor;
    c.control_rate_hz = rate;
    const AxisParams p = axis_sim::to_axis_params(c);
    const st::StabilityReport r = st::analyse(p);
    INFO(sensor << " at " << rate << " Hz: k_limit " << r.k_limit << ", k2 " << r.k2);
    CHECK(r.model.J_kg == 2.0);
    CHECK(r.verdict == ParamError::ok);
    CHECK(r.k2 >= 5.5);
  }
}

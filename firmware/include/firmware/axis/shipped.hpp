// The shipped configuration: the parameter set an axis starts with on a real controller (axisd, the MCU image) and
// that axis-sim's defaults reproduce: the paper's plant model and gains, the proposed-sampled compensator with the
// tuning of docs/compensation.md, a 1 um encoder and a 100 N torque limit. One source for both: tools/axis_sim
// builds its defaults from here (tests/test_shipped.cpp checks that they agree).
#pragma once

#include "firmware/axis/params.hpp"

namespace firmware::axis {

// The shipped set with the given compensator (the others keep the shipped estimates: f_hat = 10 N, f_o = 19.5 N,
// f_u = 5 N per direction, Kubo's threshold 1 mm/s).
AxisParams shipped_params(control::CompensatorKind kind = control::CompensatorKind::proposed_sampled) noexcept;

// "none", "conventional", "kubo", "proposed", "proposed-sampled" (or "proposed_sampled"); false for anything else.
bool compensator_from_name(const char* name, control::CompensatorKind& kind) noexcept;
const char* compensator_name(control::CompensatorKind kind) noexcept;

}  // namespace firmware::axis

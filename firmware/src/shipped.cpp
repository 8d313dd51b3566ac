#include "firmware/axis/shipped.hpp"

#include <cstring>

namespace firmware::axis {

AxisParams shipped_params(control::CompensatorKind kind) noexcept {
  AxisParams p;  // rate 1 kHz, 1 um/count, Kp 2.825e4 N/m, Kd 474 N*s/m, 100 N, the paper's J, B, Kt
  auto& c = p.compensator;
  c.kind = kind;
  c.conventional_f_pos = 10.0F;
  c.conventional_f_neg = 10.0F;
  c.kubo_threshold_mps = 1e-3F;
  c.fo_pos = 19.5F;
  c.fo_neg = 19.5F;
  c.fu_pos = 5.0F;
  c.fu_neg = 5.0F;
  return p;
}

bool compensator_from_name(const char* name, control::CompensatorKind& kind) noexcept {
  using control::CompensatorKind;
  if (name == nullptr) return false;
  if (std::strcmp(name, "none") == 0) {
    kind = CompensatorKind::none;
  } else if (std::strcmp(name, "conventional") == 0) {
    kind = CompensatorKind::conventional;
  } else if (std::strcmp(name, "kubo") == 0) {
    kind = CompensatorKind::kubo;
  } else if (std::strcmp(name, "proposed") == 0) {
    kind = CompensatorKind::proposed;
  } else if (std::strcmp(name, "proposed-sampled") == 0 || std::strcmp(name, "proposed_sampled") == 0) {
    kind = CompensatorKind::proposed_sampled;
  } else {
    return false;
  }
  return true;
}

const char* compensator_name(control::CompensatorKind kind) noexcept {
  switch (kind) {
    case control::CompensatorKind::none: return "none";
    case control::CompensatorKind::conventional: return "conventional";
    case control::CompensatorKind::kubo: return "kubo";
    case control::CompensatorKind::proposed: return "proposed";
    case control::CompensatorKind::proposed_sampled: return "proposed-sampled";
  }
  return "unknown";
}

}  // namespace firmware::axis

#include "paper_cases.hpp"

namespace axis_sim {
namespace {

SimConfig with(const SimConfig& base, const char* compensator, double f_hat, double fo, double fu) {
  SimConfig c = base;
  c.compensator = compensator;
  c.f_hat_pos = c.f_hat_neg = f_hat;
  c.fo_pos = c.fo_neg = fo;
  c.fu_pos = c.fu_neg = fu;
  return c;
}

}  // namespace

std::vector<PaperCase> paper_cases(const SimConfig& base) {
  return {
      {"exact", with(base, "exact", 0.0, 0.0, 0.0)},     {"over", with(base, "conventional", 14.0, 0.0, 0.0)},
      {"over_kubo", with(base, "kubo", 14.0, 0.0, 0.0)}, {"under", with(base, "conventional", 9.0, 0.0, 0.0)},
      {"under_kubo", with(base, "kubo", 9.0, 0.0, 0.0)}, {"proposed", with(base, "proposed", 0.0, 19.5, 5.0)},
  };
}

}  // namespace axis_sim

// The cases of the paper's Table 2, plus Kubo's variant of cases (2) and (3).
#pragma once

#include <string>
#include <vector>

#include "sim_config.hpp"

namespace axis_sim {

struct PaperCase {
  std::string name;  // exact, over, over_kubo, under, under_kubo, proposed
  SimConfig cfg;     // the base configuration with this case's compensator
};

// Table 2: (1) exact; (2) conventional f = 14 ("over"; sgn(0) = 0) and Kubo f = 14; (3) conventional f = 9 ("under")
// and Kubo f = 9; (4) proposed f_u = 5, f_o = 19.5. Plant, sensor and scenario come from base.
std::vector<PaperCase> paper_cases(const SimConfig& base);

}  // namespace axis_sim

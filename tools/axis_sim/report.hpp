// Output of axis-sim: the metrics table, JSON, and the per-case CSV time series.
#pragma once

#include <string>
#include <vector>

#include "scenario.hpp"

namespace axis_sim {

struct CaseReport {
  std::string name;
  std::string compensator;
  Metrics metrics;
};

std::string case_json(const CaseReport& c);
std::string paper_json(const SimConfig& cfg, const std::vector<CaseReport>& cases);
std::string metrics_table(const std::vector<CaseReport>& cases, double count_m);
// Writes DIR/NAME.csv (t,y,v,u,u_f,u_c); returns an error message or empty.
std::string write_csv(const std::string& dir, const std::string& name, const Series& s);

}  // namespace axis_sim

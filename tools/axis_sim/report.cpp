#include "report.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "json_out.hpp"

namespace axis_sim {
namespace {

std::string opt_ms(const std::optional<double>& x) {
  if (!x) return "never";
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", *x * 1e3);
  return b;
}

using tools_common::Json;
using tools_common::json_number;

Json opt(const std::optional<double>& x) { return x ? json_number(*x) : Json(nullptr); }

Json case_object(const CaseReport& c) {
  const Metrics& m = c.metrics;
  return Json{{"name", c.name},
              {"compensator", c.compensator},
              {"overshoot_m", json_number(m.overshoot_m)},
              {"final_error_m", json_number(m.final_error_m)},
              {"peak_to_peak_m", json_number(m.peak_to_peak_m)},
              {"limit_cycle", m.limit_cycle},
              {"velocity_reversals", m.velocity_reversals},
              {"settling_time_2pct_s", opt(m.settling_time_2pct_s)},
              {"settling_time_1count_s", opt(m.settling_time_1count_s)}};
}

}  // namespace

std::string case_json(const CaseReport& c) { return tools_common::json_text(case_object(c)); }

std::string paper_json(const SimConfig& cfg, const std::vector<CaseReport>& cases) {
  Json all = Json::array();
  for (const auto& c : cases) all.push_back(case_object(c));
  const Json j{{"control_rate_hz", json_number(cfg.control_rate_hz)},
               {"sensor", cfg.sensor},
               {"step_m", json_number(cfg.step_m)},
               {"duration_s", json_number(cfg.duration_s)},
               {"encoder_resolution_m", json_number(cfg.encoder_resolution_m)},
               {"cases", all}};
  return tools_common::json_text(j, 1) + "\n";
}

std::string metrics_table(const std::vector<CaseReport>& cases, double count_m) {
  std::ostringstream s;
  char line[256];
  std::snprintf(line, sizeof line, "%-11s %-12s %12s %13s %9s %9s %11s %10s %10s\n", "case", "compensator", "overshoot",
                "final error", "p-p", "reversals", "limit cycle", "t_2%", "t_1count");
  s << line;
  std::snprintf(line, sizeof line, "%-11s %-12s %12s %13s %9s %9s %11s %10s %10s\n", "", "", "[counts]", "[counts]",
                "[counts]", "[last .5s]", "", "[ms]", "[ms]");
  s << line;
  for (const auto& c : cases) {
    const Metrics& m = c.metrics;
    std::snprintf(line, sizeof line, "%-11s %-12s %12.2f %13.2f %9.2f %9d %11s %10s %10s\n", c.name.c_str(),
                  c.compensator.c_str(), m.overshoot_m / count_m, m.final_error_m / count_m, m.peak_to_peak_m / count_m,
                  m.velocity_reversals, m.limit_cycle ? "yes" : "no", opt_ms(m.settling_time_2pct_s).c_str(),
                  opt_ms(m.settling_time_1count_s).c_str());
    s << line;
  }
  return s.str();
}

std::string write_csv(const std::string& dir, const std::string& name, const Series& s) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return "cannot create directory '" + dir + "': " + ec.message();
  const std::string path = dir + "/" + name + ".csv";
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return "cannot write '" + path + "'";
  std::fputs("t,y,v,u,u_f,u_c\n", f);
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    std::fprintf(f, "%.9g,%.12g,%.9g,%.9g,%.9g,%.9g\n", s.t[i], s.y[i], s.v[i], s.u[i], s.u_f[i], s.u_c[i]);
  }
  const bool ok = std::fclose(f) == 0;
  return ok ? std::string{} : "error writing '" + path + "'";
}

}  // namespace axis_sim

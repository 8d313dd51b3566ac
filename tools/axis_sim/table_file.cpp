#include "table_file.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace axis_sim {

std::string write_table(const std::string& path, const firmware::control::FrictionTableParams& t) {
  std::ofstream f(path);
  if (!f) return "cannot write " + path;
  f << "# friction table: start_counts=" << t.start_counts << " cell_counts=" << t.cell_counts << " cells=" << t.cells
    << " margin_N=" << t.margin_N << " fu_fraction=" << t.fu_fraction << "\n";
  f << "node,position_counts,fs_pos_N,fs_neg_N,fc_pos_N,fc_neg_N\n";
  char line[160];
  for (int i = 0; i <= t.cells; ++i) {
    const auto k = static_cast<std::size_t>(i);
    std::snprintf(line, sizeof line, "%d,%lld,%.9g,%.9g,%.9g,%.9g\n", i,
                  static_cast<long long>(t.start_counts) + static_cast<long long>(i) * t.cell_counts,
                  static_cast<double>(t.fs_pos_N[k]), static_cast<double>(t.fs_neg_N[k]),
                  static_cast<double>(t.fc_pos_N[k]), static_cast<double>(t.fc_neg_N[k]));
    f << line;
  }
  return f ? std::string() : "cannot write " + path;
}

std::string read_table(const std::string& path, firmware::control::FrictionTableParams& t) {
  std::ifstream f(path);
  if (!f) return "cannot read " + path;
  std::string line;
  t = firmware::control::FrictionTableParams{};
  if (!std::getline(f, line)) return path + ": empty";
  long long start = 0, cell = 0;
  int cells = 0;
  float margin = 0.0F, fraction = 0.0F;
  if (std::sscanf(line.c_str(),
                  "# friction table: start_counts=%lld cell_counts=%lld cells=%d margin_N=%f fu_fraction=%f", &start,
                  &cell, &cells, &margin, &fraction) != 5) {
    return path + ":1: expected '# friction table: start_counts=S cell_counts=C cells=N margin_N=M fu_fraction=F'";
  }
  if (cells < 1 || cells > firmware::control::FrictionTableParams::kMaxCells) return path + ":1: cells out of range";
  if (start < INT32_MIN || start > INT32_MAX || cell < 1 || cell > 100000000) return path + ":1: geometry out of range";
  t.enabled = true;
  t.start_counts = static_cast<std::int32_t>(start);
  t.cell_counts = static_cast<std::int32_t>(cell);
  t.cells = cells;
  t.margin_N = margin;
  t.fu_fraction = fraction;
  if (!std::getline(f, line)) return path + ": no header row";
  int n = 0;
  for (int row = 3; std::getline(f, line); ++row) {
    if (line.empty()) continue;
    int node = 0;
    long long pos = 0;
    float v[4];
    if (std::sscanf(line.c_str(), "%d,%lld,%f,%f,%f,%f", &node, &pos, &v[0], &v[1], &v[2], &v[3]) != 6 || node != n ||
        node > cells) {
      return path + ":" + std::to_string(row) + ": expected node " + std::to_string(n) + " and its four values";
    }
    const auto k = static_cast<std::size_t>(node);
    t.fs_pos_N[k] = v[0];
    t.fs_neg_N[k] = v[1];
    t.fc_pos_N[k] = v[2];
    t.fc_neg_N[k] = v[3];
    ++n;
  }
  if (n != cells + 1) return path + ": " + std::to_string(n) + " nodes, expected " + std::to_string(cells + 1);
  if (!firmware::control::friction_table_valid(t)) return path + ": a value is outside [0, 1e6] N";
  return {};
}

}  // namespace axis_sim

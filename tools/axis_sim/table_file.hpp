// The friction table as a file (axis-sim friction-map --write-table, --friction-table FILE): CSV, one row per node.
//   # friction table: start_counts=S cell_counts=C cells=N margin_N=M fu_fraction=F
//   node,position_counts,fs_pos_N,fs_neg_N,fc_pos_N,fc_neg_N
//   0,-25000,13.1,12.9,10.0,10.1
//   ...
#pragma once

#include <string>

#include "firmware/control/friction_table.hpp"

namespace axis_sim {

// Empty on success, else why not.
std::string write_table(const std::string& path, const firmware::control::FrictionTableParams& t);
// Reads into t (enabled); empty on success, else the line and what is wrong with it.
std::string read_table(const std::string& path, firmware::control::FrictionTableParams& t);

}  // namespace axis_sim

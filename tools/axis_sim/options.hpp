// axis-sim's parameters: one table of names, units and help, read from flags (--name value, --name=value) and from
// parameter files (name = value per line, # comments). Flags override the file (--params FILE), which overrides the
// defaults.
#pragma once

#include <istream>
#include <string>
#include <vector>

#include "sim_config.hpp"

namespace axis_sim {

struct Options {
  SimConfig cfg;
  bool json = false;
  std::string csv_dir;
  std::string plot_dir;
  std::vector<std::string> explicitly_set;  // parameter names given by a flag or file
};

// Parses argv after the subcommand. Returns an empty string on success, else the error to print.
std::string parse_options(int argc, char** argv, int first, Options& out);
// Reads a parameter file's text (name = value per line, # comments) into out; `path` names it in the messages.
// Returns an error message or empty. (A function of its own so that tests/fuzz reads text without a file.)
std::string read_parameters(std::istream& in, const std::string& path, Options& out);
// Applies one "name = value" pair; returns an error message or empty.
std::string set_parameter(SimConfig& cfg, const std::string& name, const std::string& value);
// The parameter reference for --help: name, unit, default and meaning, one per line.
std::string parameter_help();
// Every parameter with its current value, as a parameter file that reproduces the run exactly (each number in the
// shortest form that reads back as the same double).
std::string dump_parameters(const SimConfig& cfg);

}  // namespace axis_sim

// Small pieces the command-line tools share: the --help scan, and running one of the project's Python scripts (the
// plots in tools/plot/) without a shell.
#pragma once

#include <string>
#include <vector>

namespace tools_common {

// $AXIS_PYTHON, else Debian's /usr/bin/python3 (where python3-matplotlib lives, even when another python3 comes
// first on PATH), else python3 from PATH.
std::string python_interpreter();

// The script: $<env_override> if that variable is set, else <source dir>/<relative_path>.
std::string script_path(const char* env_override, const std::string& relative_path);

// Runs the interpreter on the script with the arguments and waits. Returns 0 on success; otherwise prints
// "<tool>: plotting failed ..." with the command line to stderr and returns 1.
int run_python_script(const char* tool, const std::string& script, const std::vector<std::string>& args);

// True when any of argv[first..argc) is --help or -h: every tool answers it before parsing anything else.
bool wants_help(int argc, char** argv, int first);

}  // namespace tools_common

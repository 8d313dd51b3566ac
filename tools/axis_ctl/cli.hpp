// axisctl's command line: the global options, the subcommands with their own options, the help texts and the exit
// codes, all from one table. Pure (no I/O), so that tests can parse without a bus.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace axisctl {

// The exit codes that scripts rely on (axisctl --help, docs/protocol.md).
enum ExitCode : int {
  kExitOk = 0,
  kExitUsage = 1,    // bad command line (unknown option, missing or malformed value)
  kExitRefused = 2,  // the axis answered ERROR
  kExitTimeout = 3,  // no reply within --timeout, or a --wait that did not finish within --wait-timeout
  kExitBus = 4,      // the CAN interface could not be opened or failed
  kExitFaulted = 5,  // the axis faulted (or was disabled) while axisctl waited for it
  kExitVersion = 6,  // the node reports another protocol_version than axisctl's (or none)
};

// Thrown for a bad command line: main prints the message and exits with kExitUsage.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct OptionSpec {
  const char* name;        // without the dashes
  const char* value_name;  // nullptr: a flag without a value
  const char* help;
};

struct CommandSpec {
  const char* name;
  const char* arguments;  // the positional arguments as shown in the usage line
  int min_positional;
  int max_positional;
  const char* summary;
  const char* details;  // more text for `axisctl COMMAND --help` (may be empty)
  std::vector<OptionSpec> options;
};

struct GlobalOptions {
  std::string iface = "vcan0";
  int node = 1;
  double timeout_s = 1.0;
  bool lockstep = false;
  int sync_ticks = 10;  // ticks per SYNC when axisctl drives a lock-step bus
  bool json = false;
};

struct Invocation {
  GlobalOptions global;
  const CommandSpec* command = nullptr;  // nullptr with help: the tool's help
  bool help = false;
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;  // the subcommand's options given ("" for flags)

  [[nodiscard]] bool has(const std::string& name) const { return options.count(name) != 0; }
  // The option's value as a number; `fallback` when not given. Throws UsageError when malformed.
  [[nodiscard]] double number(const std::string& name, double fallback) const;
};

const std::vector<OptionSpec>& global_options();
const std::vector<CommandSpec>& commands();
const CommandSpec* find_command(const std::string& name);

// Global options may come before or after the subcommand; `--name=value` and `--name value` both work. A bare `--`
// ends the options (so that a negative target can follow). Throws UsageError.
Invocation parse_command_line(const std::vector<std::string>& args);

std::string tool_help();
std::string command_help(const CommandSpec& c);

// Strict number parsing: the whole text must be a finite number (an integer for parse_integer). Throws UsageError
// naming `what`.
double parse_number(const std::string& text, const std::string& what);
long long parse_integer(const std::string& text, const std::string& what);

}  // namespace axisctl

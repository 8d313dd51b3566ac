// sim-drive's command line and its run-time (stdin) commands (see `sim-drive --help`).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim_config.hpp"
#include "sim_hal/cia402_drive_node.hpp"

namespace sim_drive {

struct SdoAbortSpec {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;  // 0xFF: every subindex
  std::uint32_t code = 0;
};

struct Options {
  std::string iface = "vcan1";
  int node = 1;
  bool lockstep = false;
  std::uint32_t period_us = 1000;
  double initial_position_m = 0.0;
  double duration_s = 0.0;  // 0: until signalled or `quit`
  int poll_budget = 256;
  // The plant and the encoder: axis-sim's parameters (names, units, defaults).
  axis_sim::SimConfig sim;
  // "x" or "y": that axis of the XY stage (sim_hal::xy_stage_plants) with the plant `axis-sim track` and
  // `axisd --stage-axis` give it (tools/axis_sim/track_run.hpp stage_axis_setup), instead of `sim`'s plant.
  std::string stage_axis;
  sim_hal::PlantParams stage_plant{};  // set by parse() for --stage-axis
  sim_hal::PlantModelParams stage_model{};
  // Objects' power-on values.
  std::uint32_t rated_torque_mN = 10000;
  std::uint16_t max_torque_permille = 10000;
  std::uint16_t heartbeat_ms = 1000;
  std::uint8_t polarity = 0;
  std::int16_t quick_stop_option = 2;
  // Fault injection at start.
  bool no_heartbeat = false;
  std::int64_t fault_after_syncs = -1;
  std::uint16_t fault_code = 0x2310;
  std::int64_t drop_tpdo_after_syncs = -1;
  std::uint32_t drop_tpdo_count = 0;  // 0: all
  std::uint32_t tpdo_delay_us = 0;
  std::uint32_t tpdo_delay_syncs = 0;
  bool sdo_silent = false;
  std::vector<SdoAbortSpec> sdo_aborts;
  sim_hal::ModeRefusal refuse_mode_10 = sim_hal::ModeRefusal::none;
  // Output.
  std::string log;
  std::string stats_json;
  bool quiet = false;
};

// Parses argv; false with a message in `error` on a usage error. `help` is set for --help/-h.
bool parse(int argc, char** argv, Options& o, std::string& error, bool& help);
void print_help();

// The node's configuration for these options.
sim_hal::Cia402DriveConfig to_config(const Options& o);

// "0x6060:00=0x06090030" (subindex "*" or ff: every subindex); false when malformed.
bool parse_abort_spec(const std::string& s, SdoAbortSpec& out);
// Decimal or 0x-hex, within [0, max].
bool parse_uint(const std::string& s, std::uint64_t max, std::uint64_t& out);

// One stdin command line applied to the node. Returns the reply line ("ok ...", "error: ...", or the status);
// sets quit for `quit`. An empty or comment line gives an empty reply.
std::string run_command(sim_hal::Cia402DriveNode& node, const std::string& line, bool& quit);
// The text of `help` at run time.
const char* command_help();

}  // namespace sim_drive

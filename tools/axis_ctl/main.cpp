// axisctl: the host client of the axis setpoint protocol. See `axisctl --help` and docs/protocol.md.
#include <cstdio>
#include <string>
#include <vector>

#include "cli.hpp"
#include "client.hpp"
#include "commands.hpp"
#include "hal/socketcan/socketcan_bus.hpp"

int main(int argc, char** argv) {
  using namespace axisctl;
  const std::vector<std::string> args(argv + 1, argv + argc);
  Invocation inv;
  try {
    inv = parse_command_line(args);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "axisctl: %s\n", e.what());
    return kExitUsage;
  }
  if (inv.help) {
    std::fputs(inv.command != nullptr ? command_help(*inv.command).c_str() : tool_help().c_str(), stdout);
    return kExitOk;
  }
  auto opened = hal::socketcan::SocketCanBus::open(inv.global.iface);
  if (!opened) {
    std::fprintf(stderr, "axisctl: %s\n", opened.error.c_str());
    return kExitBus;
  }
  Client client(*opened.bus, inv.global);
  try {
    return run_command(inv, client);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "axisctl: %s\n", e.what());
    return kExitUsage;
  } catch (const Failure& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "axisctl: %s\n", e.what());
    return e.exit_code;
  }
}

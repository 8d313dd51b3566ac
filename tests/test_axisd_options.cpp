// axisd's command line (tools/axis_daemon/options.cpp, on CLI11): the documented flags, values and messages.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "../tools/axis_daemon/options.hpp"  // (axis-sim has an options.hpp too)

namespace {

struct Parsed {
  bool ok = false;
  bool help = false;
  std::string error;
  axisd::Options o;
};

Parsed parse(std::vector<std::string> args) {
  args.insert(args.begin(), "axisd");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  Parsed p;
  p.ok = axisd::parse(static_cast<int>(argv.size()), argv.data(), p.o, p.error, p.help);
  return p;
}

}  // namespace

TEST_CASE("axisd options: defaults, values in both spellings, flags", "[axisd][options]") {
  const auto d = parse({});
  REQUIRE(d.ok);
  CHECK(d.o.iface == "vcan0");
  CHECK(d.o.node == 1);
  CHECK(d.o.realtime_priority);
  const auto p = parse({"--iface",
                        "vcan3",
                        "--node=7",
                        "--lockstep",
                        "--no-rt",
                        "--quiet",
                        "--compensator",
                        "kubo",
                        "--initial-position",
                        "-0.25",
                        "--drive",
                        "cia402",
                        "--drive-iface=vcan4",
                        "--drive-velocity-tpdo",
                        "--drive-heartbeat-ms",
                        "50",
                        "--drive-consumer-ms",
                        "120",
                        "--stats-json",
                        "s.json",
                        "--node",
                        "9"});
  REQUIRE(p.ok);
  CHECK(p.o.iface == "vcan3");
  CHECK(p.o.node == 9);  // the last of a repeated option, as before CLI11
  CHECK(p.o.lockstep);
  CHECK_FALSE(p.o.realtime_priority);
  CHECK(p.o.quiet);
  CHECK(p.o.compensator == "kubo");
  CHECK(p.o.initial_position_m == -0.25);  // a negative value after its option
  CHECK(p.o.drive == "cia402");
  CHECK(p.o.drive_iface == "vcan4");
  CHECK(p.o.drive_velocity_tpdo);
  CHECK(p.o.drive_heartbeat_ms == 50);
  CHECK(p.o.drive_consumer_ms == 120);
  CHECK(p.o.stats_json == "s.json");
  CHECK(parse({"-h"}).help);
  CHECK(parse({"--help"}).help);
}

TEST_CASE("axisd options: CLI11's errors come out in axisd's words", "[axisd][options]") {
  const auto error = [](std::vector<std::string> args) {
    const auto p = parse(std::move(args));
    CHECK_FALSE(p.ok);
    return p.error;
  };
  CHECK(error({"--bogus"}) == "unknown option --bogus (see --help)");
  CHECK(error({"stray"}) == "unknown option stray (see --help)");
  CHECK(error({"--node"}) == "--node needs a value");
  CHECK(error({"--node", "64"}) == "--node must be an integer in 1..63");
  CHECK(error({"--node", "1x"}) == "--node must be an integer in 1..63");
  CHECK(error({"--duration", "-1"}) == "--duration must be a number of seconds >= 0");
  CHECK(error({"--compensator", "pid"}) ==
        "--compensator must be none, conventional, kubo, proposed or proposed-sampled");
  CHECK(error({"--rx-buffer", "10"}) == "--rx-buffer must be a number of bytes in 1024..268435456");
  CHECK(error({"--iface", "none", "--lockstep"}) ==
        "--iface none has no SYNC frames: it runs in real time only (not with --lockstep)");
  CHECK(error({"--drive-heartbeat-ms", "300"}) == "--drive-consumer-ms must be longer than --drive-heartbeat-ms");
  // The first bad value on the command line is the one reported.
  CHECK(error({"--status-rate", "2000", "--node", "0"}) == "--status-rate must be an integer in 0..1000 Hz");
}

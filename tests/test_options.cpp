// axis-sim's parameter names: flags, parameter files, and their errors.
#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>

#include "options.hpp"

using namespace axis_sim;

namespace {

std::string parse(std::vector<std::string> args, Options& o) {
  std::vector<char*> argv{const_cast<char*>("axis-sim"), const_cast<char*>("run")};
  for (auto& a : args) argv.push_back(a.data());
  return parse_options(static_cast<int>(argv.size()), argv.data(), 2, o);
}

}  // namespace

TEST_CASE("options: every documented parameter can be set by flag and by file", "[options]") {
  Options o;
  REQUIRE(parse({"--J", "3.5", "--fs-pos=14", "--fc", "9", "--compensator", "kubo", "--velocity-window", "4", "--json"},
                o) == "");
  CHECK(o.cfg.plant.J_kg == 3.5);
  CHECK(o.cfg.plant.friction.fs_pos_N == 14.0);
  CHECK(o.cfg.plant.friction.fs_neg_N == 13.0);
  CHECK(o.cfg.plant.friction.fc_pos_N == 9.0);
  CHECK(o.cfg.plant.friction.fc_neg_N == 9.0);
  CHECK(o.cfg.compensator == "kubo");
  CHECK(o.cfg.velocity_window_ticks == 4);
  CHECK(o.json);

  // A file with every parameter as dumped, read back, gives the same configuration; flags override the file.
  SimConfig c;
  c.plant.B_Nspm = 2.5;
  c.fo_neg = 21.0;
  c.control_rate_hz = 2000.0;
  const std::string path = "/tmp/axis_sim_test_params.txt";
  {
    std::ofstream f(path);
    f << "# comment\n" << dump_parameters(c);
  }
  Options o2;
  REQUIRE(parse({"--control-rate", "500", "--params", path}, o2) == "");
  CHECK(o2.cfg.plant.B_Nspm == 2.5);
  CHECK(o2.cfg.fo_neg == 21.0);
  CHECK(o2.cfg.control_rate_hz == 500.0);
  std::remove(path.c_str());
}

TEST_CASE("options: bad names and values are refused with a clear message", "[options]") {
  Options o;
  CHECK(parse({"--no-such-thing", "1"}, o).find("unknown parameter 'no-such-thing'") != std::string::npos);
  CHECK(parse({"--Kp", "abc"}, o).find("Kp: not a finite number") != std::string::npos);
  CHECK(parse({"--Kp", "nan"}, o).find("Kp") != std::string::npos);
  CHECK(parse({"--Kp"}, o).find("needs a value") != std::string::npos);
  CHECK(parse({"--params", "/nonexistent/file"}, o).find("cannot open") != std::string::npos);
  SimConfig c;
  c.plant.friction.fs_pos_N = 5.0;  // below fc
  CHECK(check(c).find("fs-pos") != std::string::npos);
  c = SimConfig{};
  c.compensator = "magic";
  CHECK_FALSE(check(c).empty());
  c = SimConfig{};
  c.plant.max_step_s = 0.01;  // longer than a control period
  CHECK(check(c).find("sim-step") != std::string::npos);
  CHECK(check(SimConfig{}).empty());
}

// The same hole as Axis::prepare's (tests/fuzz/fuzz_params): check() validated the delay after to_axis_params had
// raised it to drive-delay-ticks, so a negative --delay-ticks was taken as 0.
TEST_CASE("options: a delay-ticks outside [0, 8] is refused by check", "[options][fuzz]") {
  for (const char* v : {"-1", "9", "-2147483648"}) {
    Options o;
    REQUIRE(parse({"--delay-ticks", v}, o) == "");
    CHECK(check(o.cfg).find("delay-ticks must be in [0, 8]") != std::string::npos);
  }
  Options o;
  REQUIRE(parse({"--delay-ticks", "1"}, o) == "");
  CHECK(check(o.cfg).find("delay-ticks") == std::string::npos);
}

// The CAN node's own cost on the host, without a kernel: ns per frame handled (decode, act, reply) for each kind of
// frame, and per node tick (profile, axis tick, status), over the in-process loopback bus. This is the CPU side of
// "frames per second without dropping a tick"; the socket's system calls come on top (bench/can_bench.py measures
// the whole path over vcan0). Google Benchmark, host wall clock.
#include <benchmark/benchmark.h>

#include "firmware/node/axis_node.hpp"
#include "replay_drive.hpp"
#include "sim_hal/loopback_can.hpp"

namespace {

using namespace firmware;

struct Rig {
  sim_hal::LoopbackBus bus{2, 1024};
  bench::ReplayDrive drive;
  axis::Axis ax{drive};
  node::AxisNode node{ax, bus.port(0), 1};
  hal::CanFrame reply;
  Rig() {
    protocol::NodeConfig c;
    c.axis.compensator.kind = control::CompensatorKind::proposed_sampled;
    c.axis.compensator.fo_pos = c.axis.compensator.fo_neg = 19.5F;
    c.axis.compensator.fu_pos = c.axis.compensator.fu_neg = 5.0F;
    (void)node.configure(c);
    node.handle(protocol::encode_simple(1, protocol::Command::enable));
    drain();
  }
  void drain() {
    while (bus.port(1).receive(reply) == hal::CanStatus::ok) {
    }
  }
};

// One frame handled, its reply (if any) sent on the bus: the per-frame CPU cost. The host side takes the replies off
// the bus every 256 frames (amortised: a few ns per frame). No tick runs, so the error reply budget is spent after
// four malformed frames and the rest are counted, not answered: a flood's steady state.
void run(benchmark::State& state, const hal::CanFrame& f) {
  Rig rig;
  int n = 0;
  for (auto _ : state) {
    rig.node.handle(f);
    if (++n == 256) {
      rig.drain();
      n = 0;
    }
  }
}

void BM_heartbeat(benchmark::State& s) { run(s, protocol::encode_simple(1, protocol::Command::host_heartbeat)); }
void BM_get_param(benchmark::State& s) { run(s, protocol::encode_get_param(1, protocol::ParamId::kp)); }
void BM_move(benchmark::State& s) { run(s, protocol::encode_move(1, 1000, 0.1F, 2.0F)); }
void BM_malformed_flood(benchmark::State& s) {
  hal::CanFrame f = protocol::encode_simple(1, protocol::Command::enable);
  f.len = 1;  // wrong_length: over the reply budget, counted and not answered
  run(s, f);
}
void BM_other_node(benchmark::State& s) { run(s, protocol::encode_move(2, 1000)); }
void BM_set_param(benchmark::State& s) {  // the whole validation, stability certificate included
  run(s, protocol::encode_set_param(1, protocol::ParamId::fo_pos, protocol::ParamValue::of_float(19.0F)));
}

void BM_node_tick(benchmark::State& state) {
  Rig rig;
  rig.node.handle(protocol::encode_move(1, 100000, 0.1F, 2.0F));
  int n = 0;
  for (auto _ : state) {
    rig.node.tick();  // a status pair every 10 ticks, a heartbeat every 100
    if (++n == 256) {
      rig.drain();
      n = 0;
    }
  }
}

BENCHMARK(BM_heartbeat);
BENCHMARK(BM_get_param);
BENCHMARK(BM_move);
BENCHMARK(BM_malformed_flood);
BENCHMARK(BM_other_node);
BENCHMARK(BM_set_param);
BENCHMARK(BM_node_tick);

}  // namespace

BENCHMARK_MAIN();

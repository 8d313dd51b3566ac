// fuzz_node: an AxisNode on the in-process bus (sim_hal::LoopbackBus), with sim_hal::SimDrive on the paper's plant and
// the shipped parameters, fed a fuzzer-chosen sequence of frames (mostly on its own ids: the id choice is biased)
// interleaved with ticks (poll, tick, advance). Checked after every frame and tick:
//   - the command (telemetry law.u_c) is finite and |u_c| <= the torque limit the tick runs;
//   - the axis state is a valid AxisState;
//   - at most kErrorRepliesPerTick ERROR replies reach the host between two ticks, and at most one reply per frame;
//   - a refused SET_PARAM leaves node.config() unchanged (byte for byte), an accepted one reads back as written;
//   - while the profile moves, its target is inside the soft limits the tick runs (a MOVE outside them never gets in;
//     a setpoint timeout's stop may brake to a point outside limits that moved past the axis);
//   - while a setpoint stream drives the axis (STREAM_BEGIN/POINT/LAST/ABORT among the frames, with small sequence
//     numbers and positions near the axis so that streams run), the axis's target is inside the soft limits.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "firmware/axis/shipped.hpp"
#include "firmware/node/axis_node.hpp"
#include "fuzz_input.hpp"
#include "sim_hal/loopback_can.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/sim_drive.hpp"

namespace {

using namespace firmware;
using protocol::Command;
using protocol::ParamId;
using protocol::Reply;

constexpr std::uint8_t kNode = 5;
constexpr std::size_t kQueue = 256;

// Values a parameter write often gets wrong: the table's edges, just past them, zero, NaN, infinities, denormals.
float boundary_value(std::uint8_t k, const protocol::ParamInfo& info) {
  switch (k % 10) {
    case 0: return info.min_f;
    case 1: return info.max_f;
    case 2: return std::nextafter(info.max_f, 2.0F * info.max_f + 1.0F);
    case 3: return -1.0F;
    case 4: return 0.0F;
    case 5: return NAN;
    case 6: return INFINITY;
    case 7: return 1e-40F;  // denormal
    case 8: return 0.5F * (info.min_f + info.max_f);
    default: return info.max_f * 1e-3F;
  }
}

// A frame as the input chooses it: 3/4 of the time one of this node's commands with a plausible length and payload.
// `sequence` numbers the stream's points so that most arrive in order (a STREAM_BEGIN restarts it at 0).
hal::CanFrame next_frame(fuzz::Reader& in, std::uint16_t& sequence) {
  const std::uint8_t sel = in.u8();
  hal::CanFrame f;
  if (sel < 192) {
    const std::uint8_t cmd = (sel & 0x80U) != 0 ? static_cast<std::uint8_t>(1 + sel % 11) : in.u8() & 0x1FU;
    f.id = protocol::can_id(kNode, cmd);
    const std::uint8_t shape = in.u8();
    switch (static_cast<Command>(cmd)) {
      case Command::move: {
        f.len = (shape & 1U) != 0 ? 8 : 4;
        // Targets near the position mostly, else anywhere (the soft limits' edges and beyond).
        const std::int32_t t = (shape & 2U) != 0 ? in.i32() : static_cast<std::int16_t>(in.u16());
        for (std::size_t i = 0; i < 4; ++i)
          f.data[i] = static_cast<std::uint8_t>(static_cast<std::uint32_t>(t) >> (8 * i));
        for (std::size_t i = 4; i < 8; ++i) f.data[i] = in.u8();
        break;
      }
      case Command::set_param: {
        f.len = 8;
        const std::uint8_t id = (shape & 0x80U) != 0 ? in.u8() : in.u8() % 19;
        f.data[0] = id;
        if ((shape & 0x40U) != 0) {
          for (std::size_t i = 1; i < 4; ++i) f.data[i] = in.u8();
        }
        std::uint32_t bits = in.u32();
        const protocol::ParamInfo* info = protocol::find_param(id);
        if (info != nullptr && (shape & 0x30U) != 0x30U) {
          if (info->type == protocol::ParamType::f32) {
            const float v = (shape & 0x10U) != 0 ? boundary_value(static_cast<std::uint8_t>(bits), *info)
                                                 : protocol::get(protocol::NodeConfig{}, info->id).as_float() *
                                                       (0.5F + static_cast<float>(bits & 0xFFU) / 128.0F);
            bits = protocol::ParamValue::of_float(v).bits;
          } else if ((shape & 0x10U) != 0) {
            bits = static_cast<std::uint32_t>(info->min_i + static_cast<std::int32_t>(bits % 8U));
          }
        }
        for (std::size_t i = 0; i < 4; ++i) f.data[4 + i] = static_cast<std::uint8_t>(bits >> (8 * i));
        break;
      }
      case Command::stream_begin: {
        f.len = (shape & 0x0FU) != 0 ? 8 : shape >> 4 & 7U;
        f.data[0] = in.u8() & 0x0FU;  // start: a few ticks (absolute: at once, mostly; after a SYNC)
        f.data[4] = static_cast<std::uint8_t>((shape & 0x10U) != 0 ? in.u8() : 1 + in.u8() % 5);
        f.data[6] = in.u8() & 0x03U;
        f.data[7] = static_cast<std::uint8_t>(((shape & 0x20U) != 0 ? 1U : 0U) | ((in.u8() % 16U) << 4));
        if ((shape & 0x40U) != 0) f.data[7] |= 0x02U;  // reserved bit
        sequence = 0;
        break;
      }
      case Command::stream_point:
      case Command::stream_last: {
        f.len = (shape & 1U) != 0 ? 8 : 6;
        const std::uint16_t seq = (shape & 0x06U) != 0 ? sequence++ : in.u16();  // in order, or anything
        const std::int32_t pos = (shape & 0x08U) != 0 ? in.i32() : static_cast<std::int16_t>(in.u16());
        f.data[0] = static_cast<std::uint8_t>(seq);
        f.data[1] = static_cast<std::uint8_t>(seq >> 8);
        for (std::size_t i = 0; i < 4; ++i) {
          f.data[2 + i] = static_cast<std::uint8_t>(static_cast<std::uint32_t>(pos) >> (8 * i));
        }
        f.data[6] = in.u8();
        f.data[7] = in.u8();
        break;
      }
      case Command::get_param:
        f.len = (shape & 0x0FU) != 0 ? 1 : shape >> 4 & 7U;
        f.data[0] = in.u8() % 40;
        break;
      default:
        f.len = (shape & 0x0FU) != 0 ? 0 : shape >> 4 & 7U;
        for (std::size_t i = 0; i < f.len; ++i) f.data[i] = in.u8();
        break;
    }
    if (shape == 0xFF) f.flags = hal::CanFrame::kRemote;
  } else if (sel < 224) {  // broadcast: SYNC mostly
    f.id = (sel & 1U) != 0 ? protocol::kSyncCommand : in.u8() & 0x1FU;
    f.len = (sel & 2U) != 0 ? 2 : 0;
    f.data[0] = in.u8() & 0x07U;  // a few ticks at most
    f.data[1] = 0;
  } else {  // anything: other nodes, extended ids, garbage
    f = fuzz::sendable(in.frame());
  }
  return f;
}

struct Rig {
  sim_hal::LoopbackBus bus{2, kQueue};
  sim_hal::LoopbackPort& host = bus.port(1);
  sim_hal::Plant plant{sim_hal::PlantParams{}};  // the paper's plant
  sim_hal::SimDrive drive{plant, {1e-6, 100.0, false}};
  axis::Axis ax{drive};
  node::AxisNode node{ax, bus.port(0), kNode};
  int errors_since_tick = 0;

  // The host's inbox since the last call: the replies other than the periodic frames.
  int drain(Reply* last) {
    int replies = 0;
    hal::CanFrame f;
    while (host.receive(f) == hal::CanStatus::ok) {
      const Reply r = protocol::decode_reply(f);
      FUZZ_CHECK(r.kind != Reply::Kind::none && r.node == kNode);  // the node sends only well-formed frames
      if (r.kind == Reply::Kind::error) errors_since_tick++;
      if (r.kind == Reply::Kind::error || r.kind == Reply::Kind::ack || r.kind == Reply::Kind::param_value) {
        replies++;
        if (last != nullptr) *last = r;
      }
    }
    FUZZ_CHECK(errors_since_tick <= node::AxisNode::kErrorRepliesPerTick);
    return replies;
  }

  void tick() {
    const std::uint32_t timeouts = node.counters().timeouts;
    node.tick();
    drive.advance(1e-3);
    (void)drain(nullptr);
    errors_since_tick = 0;
    const auto& t = ax.telemetry();
    FUZZ_CHECK(std::isfinite(t.law.u_c) && std::fabs(t.law.u_c) <= ax.params().torque_limit);
    FUZZ_CHECK(static_cast<std::uint8_t>(ax.state()) <= static_cast<std::uint8_t>(axis::AxisState::enabling));
    // Every queued command and configuration is carried out by now: the tick runs node.config().
    const auto& n = node.config().node;
    const auto& p = node.profile();
    // A setpoint timeout's hold (profile stop) brakes where the axis is, which may be outside limits that moved past
    // it: that target is a stop's, not a MOVE's. Any other target of a moving profile is inside the limits.
    if (node.counters().timeouts != timeouts) {
      stop_target = p.target_counts();
      has_stop = true;
    }
    if (p.active() && (p.target_counts() < n.soft_limit_min_counts || p.target_counts() > n.soft_limit_max_counts)) {
      FUZZ_CHECK(has_stop && p.target_counts() == stop_target);
    }
    // (A stream that underran before its first reference gives none: the axis keeps its own target, flag off.)
    if ((node.status().flags & protocol::kFlagStreamActive) != 0) {
      FUZZ_CHECK(t.target_counts >= n.soft_limit_min_counts && t.target_counts <= n.soft_limit_max_counts);
    }
  }
  std::int32_t stop_target = 0;
  bool has_stop = false;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Reader in(data, size);
  Rig rig;
  protocol::NodeConfig shipped;
  shipped.axis = axis::shipped_params();
  FUZZ_CHECK(rig.node.configure(shipped) == protocol::ErrorCode::none);
  rig.tick();

  // The frames sent and not yet handled, in order (the node's receive queue mirrored).
  hal::CanFrame pending[kQueue];
  std::size_t head = 0;
  std::size_t count = 0;
  int ticks = 0;
  std::uint16_t sequence = 0;
  static const bool trace = std::getenv("FUZZ_TRACE") != nullptr;  // a crash's story, frame by frame
  while (!in.empty() && ticks < 3000) {
    const std::uint8_t op = in.u8();
    if (op < 160) {  // a frame for the node's queue
      const hal::CanFrame f = next_frame(in, sequence);
      if (count < kQueue && rig.host.send(f) == hal::CanStatus::ok) pending[(head + count++) % kQueue] = f;
      if (trace) {
        std::fprintf(stderr, "frame id 0x%03x len %u flags %u data", static_cast<unsigned>(f.id), f.len, f.flags);
        for (std::size_t i = 0; i < 8; ++i) std::fprintf(stderr, " %02x", f.data[i]);
        std::fprintf(stderr, "\n");
      }
      continue;
    }
    // Ticks, each after a poll: frame by frame (checking each one's reply) or in one poll(budget).
    const int n = 1 + (op & 0x07);
    const bool one_by_one = (op & 0x08U) == 0;
    const int budget = 1 + in.u8() % 32;
    for (int k = 0; k < n; ++k, ++ticks) {
      if (one_by_one) {
        for (int i = 0; i < budget && count > 0; ++i) {
          const hal::CanFrame f = pending[head];
          head = (head + 1) % kQueue;
          count--;
          unsigned char before[sizeof(protocol::NodeConfig)];
          std::memcpy(before, &rig.node.config(), sizeof before);
          const auto r = rig.node.poll(1);
          FUZZ_CHECK(r.frames == 1);
          Reply reply;
          const int replies = rig.drain(&reply);
          FUZZ_CHECK(replies <= 1);
          const protocol::Request q = protocol::decode(f, kNode);
          if (q.kind == protocol::Request::Kind::command && q.command == Command::set_param && replies == 1) {
            if (reply.kind == Reply::Kind::error) {
              FUZZ_CHECK(std::memcmp(before, &rig.node.config(), sizeof before) == 0);
            } else {
              FUZZ_CHECK(reply.kind == Reply::Kind::param_value && reply.param == q.param);
              FUZZ_CHECK(protocol::get(rig.node.config(), q.param).bits == q.value.bits);
            }
          }
          if (replies == 0 && q.kind == protocol::Request::Kind::command && q.command == Command::set_param) {
            // No reply: only when the error budget was used up; then nothing changed either.
            FUZZ_CHECK(std::memcmp(before, &rig.node.config(), sizeof before) == 0);
          }
          if (r.sync_ticks > 0) break;
        }
      } else {
        const auto r = rig.node.poll(budget);
        FUZZ_CHECK(r.frames <= budget && static_cast<std::size_t>(r.frames) <= count);
        head = (head + static_cast<std::size_t>(r.frames)) % kQueue;
        count -= static_cast<std::size_t>(r.frames);
        FUZZ_CHECK(rig.drain(nullptr) <= r.frames);
      }
      rig.tick();
      if (trace) {
        const auto& p = rig.node.profile();
        std::fprintf(stderr, "tick %d: state %d, profile %s target %d, soft limits [%d, %d]\n", ticks,
                     static_cast<int>(rig.ax.state()), p.active() ? "active" : "idle", p.target_counts(),
                     rig.node.config().node.soft_limit_min_counts, rig.node.config().node.soft_limit_max_counts);
      }
    }
  }
  return 0;
}

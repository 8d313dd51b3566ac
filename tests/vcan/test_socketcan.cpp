// hal::socketcan::SocketCanBus over a real (virtual) CAN interface: AXIS_IFACE, default vcan0. Labelled vcan: runs on
// a host with vcan0 or inside tools/vcan-vm. Each test uses its own identifiers and filters, so other traffic on the
// interface does not disturb it.
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

#include "hal/socketcan/socketcan_bus.hpp"

using hal::BusState;
using hal::CanFilter;
using hal::CanFrame;
using hal::CanStatus;
using hal::socketcan::SocketCanBus;
using hal::socketcan::SocketCanOptions;

namespace {

constexpr std::int64_t kWaitNs = 2'000'000'000;  // generous: the VM is slow
constexpr std::int64_t kAbsentNs = 100'000'000;  // how long "nothing arrives" is watched

std::string test_iface() {
  const char* e = std::getenv("AXIS_IFACE");
  return e != nullptr && *e != '\0' ? e : "vcan0";
}

std::unique_ptr<SocketCanBus> open_bus(const SocketCanOptions& options = {}) {
  auto r = SocketCanBus::open(test_iface(), options);
  INFO(r.error);
  REQUIRE(r);
  return std::move(r.bus);
}

CanFrame frame(std::uint32_t id, std::uint8_t len = 0, std::uint8_t flags = 0) {
  CanFrame f;
  f.id = id;
  f.len = len;
  f.flags = flags;
  for (std::size_t i = 0; i < len && (flags & CanFrame::kRemote) == 0; ++i)
    f.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  return f;
}

// Only the identifiers of this test: other tests may share the interface.
void only(SocketCanBus& bus, std::uint32_t id, std::uint32_t mask = CanFrame::kStandardIdMask, bool extended = false) {
  const CanFilter f{id, mask, extended};
  REQUIRE(bus.set_filters(&f, 1) == CanStatus::ok);
}

// The next data frame within timeout_ns, or would_block.
CanStatus receive_within(SocketCanBus& bus, CanFrame& out, std::int64_t timeout_ns = kWaitNs) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::nanoseconds(timeout_ns);
  for (;;) {
    const CanStatus s = bus.receive(out);
    if (s != CanStatus::would_block) return s;
    const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return CanStatus::would_block;
    (void)bus.wait_readable(left.count());
  }
}

std::uint64_t realtime_ns() {
  struct timespec ts {};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}

bool run(const std::string& cmd) { return std::system((cmd + " >/dev/null 2>&1").c_str()) == 0; }

}  // namespace

TEST_CASE("socketcan: open and close", "[socketcan][vcan]") {
  for (int i = 0; i < 3; ++i) {  // closing frees the socket: opening again works
    auto bus = open_bus();
    CHECK(bus->fd() >= 0);
    CHECK(bus->ifindex() > 0);
    CHECK(std::string(bus->iface()) == test_iface());
    CHECK(bus->bus_state() == BusState::error_active);
    CHECK(bus->last_error() == 0);
  }
}

TEST_CASE("socketcan: an empty queue answers would_block at once", "[socketcan][vcan]") {
  auto bus = open_bus();
  only(*bus, 0x7F0);
  CanFrame f;
  const auto t0 = std::chrono::steady_clock::now();
  CHECK(bus->receive(f) == CanStatus::would_block);
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(100));
  CHECK_FALSE(bus->wait_readable(1'000'000));
  CHECK(bus->counters().rx_frames == 0);
}

TEST_CASE("socketcan: frames between two sockets", "[socketcan][vcan]") {
  auto a = open_bus();
  auto b = open_bus();
  only(*b, 0x110, 0x7F0);
  const CanFilter ext{0x1110000, 0x1FFF0000, true};
  const CanFilter both[] = {{0x110, 0x7F0, false}, ext};
  REQUIRE(b->set_filters(both, 2) == CanStatus::ok);

  REQUIRE(a->send(frame(0x111, 8)) == CanStatus::ok);
  CanFrame got;
  REQUIRE(receive_within(*b, got) == CanStatus::ok);
  CHECK(got.id == 0x111);
  CHECK(got.len == 8);
  CHECK(got.flags == 0);
  CHECK(got.data[0] == 0xA0);
  CHECK(got.data[7] == 0xA7);

  REQUIRE(a->send(frame(0x1112345, 3, CanFrame::kExtended)) == CanStatus::ok);
  REQUIRE(receive_within(*b, got) == CanStatus::ok);
  CHECK(got.id == 0x1112345);
  CHECK(got.flags == CanFrame::kExtended);
  CHECK(got.len == 3);
  CHECK(got.data[2] == 0xA2);

  REQUIRE(a->send(frame(0x112, 4, CanFrame::kRemote)) == CanStatus::ok);
  REQUIRE(receive_within(*b, got) == CanStatus::ok);
  CHECK(got.id == 0x112);
  CHECK(got.flags == CanFrame::kRemote);
  CHECK(got.len == 4);  // the requested length
  CHECK(got.data[0] == 0);

  REQUIRE(a->send(frame(0x113, 0)) == CanStatus::ok);
  REQUIRE(receive_within(*b, got) == CanStatus::ok);
  CHECK(got.len == 0);

  CHECK(a->counters().tx_frames == 4);
  CHECK(b->counters().rx_frames == 4);
  CHECK(a->send(frame(0x800)) == CanStatus::invalid_frame);
  CHECK(a->send(frame(0x111, 8, CanFrame::kFd)) == CanStatus::invalid_frame);  // FD not enabled
}

TEST_CASE("socketcan: receive filters", "[socketcan][vcan]") {
  auto a = open_bus();
  auto b = open_bus();
  only(*b, 0x120, 0x7F8);                                                   // 0x120..0x127, standard only
  REQUIRE(a->send(frame(0x128)) == CanStatus::ok);                          // outside the mask
  REQUIRE(a->send(frame(0x121, 0, CanFrame::kExtended)) == CanStatus::ok);  // right bits, wrong format
  REQUIRE(a->send(frame(0x127, 1)) == CanStatus::ok);
  CanFrame got;
  REQUIRE(receive_within(*b, got) == CanStatus::ok);
  CHECK(got.id == 0x127);
  CHECK(got.flags == 0);
  CHECK(receive_within(*b, got, kAbsentNs) == CanStatus::would_block);

  // Extended only.
  only(*b, 0x1ABCD00, 0x1FFFFF00, true);
  REQUIRE(a->send(frame(0x100, 0)) == CanStatus::ok);
  REQUIRE(a->send(frame(0x1ABCD42, 0, CanFrame::kExtended)) == CanStatus::ok);
  REQUIRE(receive_within(*b, got) == CanStatus::ok);
  CHECK(got.id == 0x1ABCD42);
  CHECK(got.flags == CanFrame::kExtended);
  CHECK(receive_within(*b, got, kAbsentNs) == CanStatus::would_block);

  // Too many: refused, the old ones stay.
  CanFilter many[hal::CanBus::kMaxFilters + 1] = {};
  CHECK(b->set_filters(many, hal::CanBus::kMaxFilters + 1) == CanStatus::invalid_frame);
  REQUIRE(a->send(frame(0x1ABCD43, 0, CanFrame::kExtended)) == CanStatus::ok);
  REQUIRE(receive_within(*b, got) == CanStatus::ok);
  CHECK(got.id == 0x1ABCD43);

  // A filter that cannot match (an id bit above the 11-bit range kept by the mask) lets nothing through.
  only(*b, 0x1000 | 0x130, 0x1FFF);
  REQUIRE(a->send(frame(0x130)) == CanStatus::ok);
  CHECK(receive_within(*b, got, kAbsentNs) == CanStatus::would_block);

  // No filters: everything (the kernel's empty list would mean nothing).
  REQUIRE(b->set_filters(nullptr, 0) == CanStatus::ok);
  REQUIRE(a->send(frame(0x131)) == CanStatus::ok);
  bool seen = false;
  while (!seen && receive_within(*b, got) == CanStatus::ok) seen = got.id == 0x131;
  CHECK(seen);
}

TEST_CASE("socketcan: receive-own and loopback options", "[socketcan][vcan]") {
  SocketCanOptions own;
  own.receive_own = true;
  auto a = open_bus(own);
  auto plain = open_bus();
  only(*a, 0x140, 0x7F0);
  only(*plain, 0x140, 0x7F0);
  CanFrame got;

  REQUIRE(a->send(frame(0x141)) == CanStatus::ok);
  REQUIRE(receive_within(*a, got) == CanStatus::ok);  // its own frame
  CHECK(got.id == 0x141);
  REQUIRE(plain->send(frame(0x142)) == CanStatus::ok);
  REQUIRE(receive_within(*plain, got) == CanStatus::ok);  // a's frame reached plain
  CHECK(got.id == 0x141);
  CHECK(receive_within(*plain, got, kAbsentNs) == CanStatus::would_block);  // but not its own (0x142)
  REQUIRE(receive_within(*a, got) == CanStatus::ok);
  CHECK(got.id == 0x142);

  SocketCanOptions quiet;
  quiet.loopback = false;
  auto q = open_bus(quiet);
  REQUIRE(q->send(frame(0x143)) == CanStatus::ok);  // no other socket on this host sees it
  CHECK(receive_within(*a, got, kAbsentNs) == CanStatus::would_block);
}

TEST_CASE("socketcan: kernel receive timestamps", "[socketcan][vcan]") {
  auto a = open_bus();
  auto b = open_bus();
  only(*b, 0x150, 0x7F0);
  const std::uint64_t before = realtime_ns();
  constexpr int kFrames = 20;
  for (int i = 0; i < kFrames; ++i) REQUIRE(a->send(frame(0x150, 1)) == CanStatus::ok);
  std::uint64_t last = 0;
  for (int i = 0; i < kFrames; ++i) {
    CanFrame got;
    REQUIRE(receive_within(*b, got) == CanStatus::ok);
    CHECK(got.timestamp_ns != 0);
    CHECK(got.timestamp_ns >= last);  // in order of arrival
    // CLOCK_REALTIME; 1 s either side allows for a wall clock stepped by the VM's RTC.
    CHECK(got.timestamp_ns + 1'000'000'000ULL >= before);
    CHECK(got.timestamp_ns <= realtime_ns() + 1'000'000'000ULL);
    last = got.timestamp_ns;
  }
}

TEST_CASE("socketcan: a non-existent interface gets a clear error", "[socketcan][vcan]") {
  const auto r = SocketCanBus::open("nosuch0");
  CHECK_FALSE(r);
  CHECK(r.error_number == ENODEV);
  INFO(r.error);
  CHECK(r.error.find("no network interface named 'nosuch0'") != std::string::npos);
  CHECK(r.error.find("ip link add dev nosuch0 type vcan && ip link set up nosuch0") != std::string::npos);

  const auto lo = SocketCanBus::open("lo");
  CHECK_FALSE(lo);
  INFO(lo.error);
  CHECK(lo.error.find("'lo' is not a CAN interface") != std::string::npos);
}

TEST_CASE("socketcan: an interface that is down gets a clear error", "[socketcan][vcan]") {
  if (geteuid() != 0) {
    WARN("not root: cannot create vcandown0, skipped");
    return;
  }
  (void)run("ip link del dev vcandown0");
  REQUIRE(run("ip link add dev vcandown0 type vcan"));
  const auto r = SocketCanBus::open("vcandown0");
  (void)run("ip link del dev vcandown0");
  CHECK_FALSE(r);
  CHECK(r.error_number == ENETDOWN);
  INFO(r.error);
  CHECK(r.error.find("'vcandown0' is down") != std::string::npos);
  CHECK(r.error.find("ip link set up vcandown0") != std::string::npos);
}

TEST_CASE("socketcan: CAN FD needs an FD interface", "[socketcan][vcan]") {
  SocketCanOptions fd;
  fd.fd_frames = true;
  if (geteuid() != 0) {
    WARN("not root: cannot create vcan interfaces with a chosen MTU, skipped");
    return;
  }
  (void)run("ip link del dev vcancl0");
  REQUIRE(run("ip link add dev vcancl0 type vcan && ip link set vcancl0 mtu 16 && ip link set up vcancl0"));
  const auto classic = SocketCanBus::open("vcancl0", fd);
  (void)run("ip link del dev vcancl0");
  CHECK_FALSE(classic);
  INFO(classic.error);
  CHECK(classic.error.find("'vcancl0' has MTU 16") != std::string::npos);
  CHECK(classic.error.find("ip link set vcancl0 mtu 72") != std::string::npos);

  (void)run("ip link del dev vcanfd0");
  REQUIRE(run("ip link add dev vcanfd0 type vcan && ip link set vcanfd0 mtu 72 && ip link set up vcanfd0"));
  auto ra = SocketCanBus::open("vcanfd0", fd);
  auto rb = SocketCanBus::open("vcanfd0", fd);
  auto rc = SocketCanBus::open("vcanfd0");  // classic only: never sees an FD frame
  INFO(ra.error);
  REQUIRE(ra);
  REQUIRE(rb);
  REQUIRE(rc);
  REQUIRE(ra.bus->send(frame(0x160, 64, CanFrame::kFd)) == CanStatus::ok);
  REQUIRE(ra.bus->send(frame(0x161, 8)) == CanStatus::ok);
  CanFrame got;
  REQUIRE(receive_within(*rb.bus, got) == CanStatus::ok);
  CHECK(got.id == 0x160);
  CHECK(got.flags == CanFrame::kFd);
  CHECK(got.len == 64);
  CHECK(got.data[63] == static_cast<std::uint8_t>(0xA0 + 63));
  REQUIRE(receive_within(*rb.bus, got) == CanStatus::ok);
  CHECK(got.id == 0x161);
  CHECK(got.flags == 0);
  REQUIRE(receive_within(*rc.bus, got) == CanStatus::ok);
  CHECK(got.id == 0x161);
  (void)run("ip link del dev vcanfd0");
}

TEST_CASE("socketcan: error frames set the bus state, bus off refuses sends", "[socketcan][vcan]") {
  // vcan has no controller, but a raw socket may write an error frame, which the kernel hands to the sockets whose
  // error mask selects it: the whole path from socket to bus_state(), end to end.
  auto bus = open_bus();
  only(*bus, 0x170, 0x7F0);
  const int raw = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  REQUIRE(raw >= 0);
  struct sockaddr_can addr {};
  addr.can_family = AF_CAN;
  addr.can_ifindex = bus->ifindex();
  REQUIRE(::bind(raw, reinterpret_cast<struct sockaddr*>(&addr), sizeof addr) == 0);
  auto inject = [&](canid_t classes, std::uint8_t crtl) {
    struct can_frame e {};
    e.can_id = CAN_ERR_FLAG | classes;
    e.len = CAN_ERR_DLC;
    e.data[1] = crtl;
    e.data[6] = 200;
    e.data[7] = 3;
    return ::write(raw, &e, sizeof e) == static_cast<ssize_t>(sizeof e);
  };
  auto settle = [&] {  // error frames are consumed by receive(); no data frame is coming
    CanFrame f;
    (void)bus->wait_readable(kWaitNs);
    for (int i = 0; i < 4; ++i) (void)bus->receive(f);
  };

  REQUIRE(inject(CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_TX_PASSIVE));
  settle();
  CHECK(bus->bus_state() == BusState::error_passive);
  CHECK(bus->counters().error_frames == 1);
  CHECK(bus->counters().tx_error_count == 200);
  CHECK(bus->counters().rx_error_count == 3);

  REQUIRE(inject(CAN_ERR_BUSOFF, 0));
  settle();
  CHECK(bus->bus_state() == BusState::bus_off);
  CHECK(bus->send(frame(0x171)) == CanStatus::bus_off);

  // An error frame, then a data frame: one receive() consumes the first and returns the second.
  REQUIRE(inject(CAN_ERR_RESTARTED, 0));
  auto other = open_bus();
  REQUIRE(other->send(frame(0x172, 2)) == CanStatus::ok);
  CanFrame got;
  REQUIRE(receive_within(*bus, got) == CanStatus::ok);
  CHECK(got.id == 0x172);
  CHECK(bus->bus_state() == BusState::error_active);
  CHECK(bus->counters().error_frames == 3);
  CHECK(bus->send(frame(0x171)) == CanStatus::ok);
  ::close(raw);
}

TEST_CASE("socketcan: a transmit flood with nobody reading", "[socketcan][vcan]") {
  // What vcan does when frames are sent faster than anybody reads (docs/architecture.md): vcan has no transmit queue
  // (txqueuelen 0, noqueue), so the sender never gets would_block; frames that do not fit a receiver's socket buffer
  // are dropped there. The kernel counts the drops per socket and reports the count with the next frame that socket
  // receives (SO_RXQ_OVFL), so rx_dropped is up to date only after one more frame got through.
  auto a = open_bus();
  SocketCanOptions small;
  small.receive_buffer_bytes = 4096;
  auto b = open_bus(small);
  only(*b, 0x180, 0x7F0);
  constexpr int kAttempts = 20000;
  int ok = 0;
  int would_block = 0;
  int io_error = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kAttempts; ++i) {
    CanFrame f = frame(0x180, 8);
    f.id = 0x180 | static_cast<std::uint32_t>(i % 2);
    switch (a->send(f)) {
      case CanStatus::ok: ++ok; break;
      case CanStatus::would_block: ++would_block; break;
      default: ++io_error; break;
    }
  }
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int received = 0;
  CanFrame got;
  while (receive_within(*b, got, kAbsentNs) == CanStatus::ok) ++received;
  const std::uint32_t dropped_before_next = b->counters().rx_dropped;
  REQUIRE(a->send(frame(0x18F)) == CanStatus::ok);
  REQUIRE(receive_within(*b, got) == CanStatus::ok);
  CHECK(got.id == 0x18F);
  const hal::CanCounters c = b->counters();
  WARN("flood: " << ok << " sent, " << would_block << " would_block, " << io_error << " io_error in " << elapsed_s
                 << " s; receiver with a 4 KiB buffer got " << received << ", dropped " << c.rx_dropped << " ("
                 << dropped_before_next << " known before the next frame)");
  CHECK(io_error == 0);
  CHECK(would_block == 0);
  CHECK(ok == kAttempts);
  CHECK(received > 0);
  CHECK(received < kAttempts);
  CHECK(static_cast<int>(c.rx_dropped) + received == ok);
}

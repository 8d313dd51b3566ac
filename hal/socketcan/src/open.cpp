// SocketCanBus::open: the socket, its options and the interface checks, each failure with a text that says what to
// do. Only here do we allocate (the error text) and make the slow checks; the I/O calls are in socketcan_bus.cpp.
#include <fcntl.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <new>

#include "hal/socketcan/socketcan_bus.hpp"

namespace hal::socketcan {
namespace {

std::string errno_text(int err) {
  const char* name = strerrorname_np(err);
  const char* desc = strerrordesc_np(err);
  std::string s = name != nullptr ? name : "errno " + std::to_string(err);
  if (desc != nullptr) s += std::string(": ") + desc;
  return s;
}

bool is_permission(int err) { return err == EPERM || err == EACCES; }

std::string permission_hint() {
  return " Raw CAN sockets are normally open to every user; a container or sandbox may forbid them (allow the "
         "AF_CAN address family, or grant CAP_NET_RAW), or run as root.";
}

OpenResult fail(int fd, int err, std::string text) {
  if (fd >= 0) ::close(fd);
  OpenResult r;
  r.error = std::move(text);
  r.error_number = err;
  return r;
}

std::string socket_error(int err) {
  std::string base = "cannot open a raw CAN socket (" + errno_text(err) + ").";
  if (err == EAFNOSUPPORT) {
    return base +
           " The running kernel has no CAN support (CONFIG_CAN; as a module: modprobe can can-raw). Run the "
           "command where vcan0 exists instead: tools/vcan-vm -- CMD";
  }
  if (err == EPROTONOSUPPORT) return base + " The kernel has CAN but not raw sockets: modprobe can-raw";
  if (is_permission(err)) return base + permission_hint();
  return base;
}

std::string setsockopt_error(std::string_view what, std::string_view iface, int err) {
  std::string s =
      "setsockopt(" + std::string(what) + ") on " + std::string(iface) + " failed (" + errno_text(err) + ").";
  if (is_permission(err)) s += permission_hint();
  return s;
}

// ifr_name must be NUL-terminated and shorter than IFNAMSIZ.
bool fill_name(struct ifreq& ifr, std::string_view iface) {
  if (iface.empty() || iface.size() >= IFNAMSIZ) return false;
  std::memset(&ifr, 0, sizeof ifr);
  std::memcpy(ifr.ifr_name, iface.data(), iface.size());
  return true;
}

}  // namespace

OpenResult SocketCanBus::open(std::string_view iface, const SocketCanOptions& options) noexcept {
  const std::string name(iface);
  struct ifreq ifr {};
  if (!fill_name(ifr, iface)) {
    return fail(-1, 0,
                "invalid CAN interface name '" + name + "': it must have 1 to " + std::to_string(IFNAMSIZ - 1) +
                    " characters (e.g. vcan0, can0).");
  }

  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int err = errno;
    return fail(-1, err, socket_error(err));
  }

  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    const int err = errno;
    if (err == ENODEV) {
      return fail(fd, err,
                  "no network interface named '" + name + "' (ENODEV). For a virtual CAN bus, create it (as root): " +
                      "ip link add dev " + name + " type vcan && ip link set up " + name +
                      " (the vcan module: modprobe vcan); for a real controller check `ip -details link show`.");
    }
    return fail(fd, err, "cannot look up interface '" + name + "' (" + errno_text(err) + ").");
  }
  const int ifindex = ifr.ifr_ifindex;

  if (::ioctl(fd, SIOCGIFHWADDR, &ifr) == 0 && ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    return fail(fd, 0,
                "'" + name + "' is not a CAN interface (link type " + std::to_string(ifr.ifr_hwaddr.sa_family) +
                    "); use a vcan or can interface (`ip -details link show type vcan`).");
  }

  if (::ioctl(fd, SIOCGIFFLAGS, &ifr) < 0) {
    const int err = errno;
    return fail(fd, err, "cannot read the flags of '" + name + "' (" + errno_text(err) + ").");
  }
  if ((ifr.ifr_flags & IFF_UP) == 0) {
    return fail(fd, ENETDOWN,
                "CAN interface '" + name + "' is down. Bring it up (as root): ip link set up " + name +
                    " (a real controller also needs its bitrate: ip link set " + name +
                    " up type can bitrate 500000).");
  }

  if (options.fd_frames) {
    if (::ioctl(fd, SIOCGIFMTU, &ifr) == 0 && ifr.ifr_mtu != static_cast<int>(CANFD_MTU)) {
      return fail(fd, 0,
                  "CAN FD requested but '" + name + "' has MTU " + std::to_string(ifr.ifr_mtu) +
                      " (classic CAN only). For a vcan: ip link set " + name + " mtu 72; for a real controller: ip " +
                      "link set " + name + " type can bitrate B dbitrate D fd on.");
    }
  }

  const int on = 1;
  const int loopback = options.loopback ? 1 : 0;
  const int own = options.receive_own ? 1 : 0;
  const int fd_frames = options.fd_frames ? 1 : 0;
  const can_err_mask_t err_mask = options.error_mask;
  struct Opt {
    int level;
    int opt;
    const void* value;
    socklen_t size;
    const char* what;
    bool required;
  };
  const Opt opts[] = {
      {SOL_CAN_RAW, CAN_RAW_LOOPBACK, &loopback, sizeof loopback, "CAN_RAW_LOOPBACK", true},
      {SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own, "CAN_RAW_RECV_OWN_MSGS", true},
      {SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &fd_frames, sizeof fd_frames, "CAN_RAW_FD_FRAMES", options.fd_frames},
      {SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask, "CAN_RAW_ERR_FILTER", true},
      {SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on, "SO_TIMESTAMPNS", true},
      // Drop counts are a diagnostic; an old kernel without them still gives a working bus.
      {SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on, "SO_RXQ_OVFL", false},
  };
  for (const Opt& o : opts) {
    if (::setsockopt(fd, o.level, o.opt, o.value, o.size) < 0 && o.required) {
      const int err = errno;
      return fail(fd, err, setsockopt_error(o.what, name, err));
    }
  }
  if (options.receive_buffer_bytes > 0) {
    const int bytes = options.receive_buffer_bytes;
    if (::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof bytes) < 0) {
      const int err = errno;
      return fail(fd, err, setsockopt_error("SO_RCVBUF", name, err));
    }
  }

  struct sockaddr_can addr {};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (::bind(fd, reinterpret_cast<const struct sockaddr*>(&addr), sizeof addr) < 0) {
    const int err = errno;
    std::string s = "cannot bind the CAN socket to '" + name + "' (" + errno_text(err) + ").";
    if (err == ENODEV) s += " The interface vanished or is not a CAN interface.";
    if (is_permission(err)) s += permission_hint();
    return fail(fd, err, std::move(s));
  }

  OpenResult r;
  r.bus.reset(new (std::nothrow) SocketCanBus(fd, ifindex, iface, options));
  if (!r.bus) return fail(fd, ENOMEM, "out of memory opening '" + name + "'.");
  return r;
}

}  // namespace hal::socketcan

#include "ftsmc/hal/socketcan_port.hpp"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

namespace ftsmc::hal {

SocketCanPort::~SocketCanPort() { close(); }

void SocketCanPort::close() {
  if (fd_ >= 0) {
    flush();
    ::close(fd_);
  }
  fd_ = -1;
  rx_n_ = rx_pos_ = tx_n_ = 0;
  rx_empty_ = tx_error_ = false;
  socket_drops_ = controller_overflows_ = 0;
}

void SocketCanPort::note_socket_drops(const msghdr& h) {
  for (const cmsghdr* c = CMSG_FIRSTHDR(&h); c != nullptr;
       c = CMSG_NXTHDR(const_cast<msghdr*>(&h), const_cast<cmsghdr*>(c))) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL &&
        c->cmsg_len >= CMSG_LEN(sizeof(uint32_t))) {
      uint32_t drops = 0;
      std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
      // Cumulative since the socket was opened (wraps at 2^32): keep the
      // newest value, messages arrive in order.
      socket_drops_ = drops;
    }
  }
}

bool SocketCanPort::add_filter(uint32_t std_id) {
  if (n_filters_ == kMaxFilters || std_id > kCanStdIdMask) return false;
  filters_[n_filters_++] = std_id;
  return true;
}

OpenStatus SocketCanPort::open(const char* ifname) {
  close();
  if (std::strlen(ifname) >= IFNAMSIZ) {
    std::snprintf(msg_, sizeof msg_, "CAN interface name '%s' is longer than %d characters",
                  ifname, IFNAMSIZ - 1);
    return OpenStatus::kNameTooLong;
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) {
    std::snprintf(msg_, sizeof msg_,
                  "socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: %s. This kernel has no CAN "
                  "support (modprobe can can-raw vcan) - on this machine run under "
                  "host_sim/scripts/vcan-run -- CMD",
                  std::strerror(errno));
    return OpenStatus::kNoCanSupport;
  }
  const unsigned idx = if_nametoindex(ifname);
  if (idx == 0) {
    std::snprintf(msg_, sizeof msg_,
                  "CAN interface '%s' does not exist: create it with 'sudo modprobe vcan && sudo ip "
                  "link add dev %s type vcan && sudo ip link set up %s' (or run under "
                  "host_sim/scripts/vcan-run, which exports FTSMC_CAN_IFACE)",
                  ifname, ifname, ifname);
    ::close(fd);
    return OpenStatus::kNoSuchInterface;
  }
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, ifname, std::strlen(ifname) + 1);
  if (ioctl(fd, SIOCGIFFLAGS, &ifr) == 0 && (ifr.ifr_flags & IFF_UP) == 0) {
    std::snprintf(msg_, sizeof msg_,
                  "CAN interface '%s' is down: bring it up with 'sudo ip link set up %s'", ifname,
                  ifname);
    ::close(fd);
    return OpenStatus::kInterfaceDown;
  }
  // Exact-match filters on the 11-bit ids we need: the kernel drops the
  // rest, so a busy bus does not wake us for other nodes' traffic.
  if (n_filters_ > 0) {
    can_filter flt[kMaxFilters];
    for (size_t i = 0; i < n_filters_; ++i) {
      flt[i].can_id = filters_[i];
      flt[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, flt,
                   static_cast<socklen_t>(n_filters_ * sizeof(can_filter))) != 0) {
      std::snprintf(msg_, sizeof msg_, "CAN_RAW_FILTER on '%s': %s", ifname, std::strerror(errno));
      ::close(fd);
      return OpenStatus::kSocketError;
    }
  }
  // Bus errors come as error frames: controller problems (warning/passive),
  // bus-off, restarts, lost arbitration is not an error.
  const can_err_mask_t err_mask =
      error_frames_on_ ? (CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX |
                          CAN_ERR_ACK | CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED)
                       : 0u;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0) {
    std::snprintf(msg_, sizeof msg_, "CAN_RAW_ERR_FILTER on '%s': %s", ifname,
                  std::strerror(errno));
    ::close(fd);
    return OpenStatus::kSocketError;
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(idx);
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    std::snprintf(msg_, sizeof msg_, "bind to CAN interface '%s': %s", ifname,
                  std::strerror(errno));
    ::close(fd);
    return OpenStatus::kSocketError;
  }
  // The socket's count of frames it dropped because its receive queue was
  // full (SO_RXQ_OVFL: a cumulative counter in every received message's
  // ancillary data); with the controller's overflow reports it is rx_lost().
  const int one = 1;
  if (setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0) {
    std::snprintf(msg_, sizeof msg_, "SO_RXQ_OVFL on '%s': %s", ifname, std::strerror(errno));
    ::close(fd);
    return OpenStatus::kSocketError;
  }
  const int fl = fcntl(fd, F_GETFL, 0);
  if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) != 0) {
    std::snprintf(msg_, sizeof msg_, "O_NONBLOCK on '%s': %s", ifname, std::strerror(errno));
    ::close(fd);
    return OpenStatus::kSocketError;
  }
  fd_ = fd;
  std::snprintf(msg_, sizeof msg_, "opened CAN interface '%s'", ifname);
  return OpenStatus::kOk;
}

namespace {
can_frame to_kernel(const CanFrame& f) {
  can_frame cf{};
  cf.can_id = f.id;
  if (f.extended()) cf.can_id |= CAN_EFF_FLAG;
  if (f.rtr()) cf.can_id |= CAN_RTR_FLAG;
  cf.can_dlc = f.dlc;
  std::memcpy(cf.data, f.data, sizeof cf.data);
  return cf;
}
static_assert(sizeof(can_frame) == 16, "classic CAN frame buffer size");
}  // namespace

CanStatus SocketCanPort::send(const CanFrame& f) {
  if (fd_ < 0) return CanStatus::kNotOpen;
  if (!frame_is_valid(f) || f.error()) return CanStatus::kInvalidFrame;
  if (bus_state_ == BusState::kBusOff) return CanStatus::kBusOff;
  if (!batching_) return write_one(f);
  if (tx_error_) {
    tx_error_ = false;
    return CanStatus::kError;
  }
  if (tx_n_ == kTxQueue) {
    const CanStatus s = flush();
    if (s == CanStatus::kError) {
      tx_error_ = false;
      return s;
    }
    if (tx_n_ == kTxQueue) {
      ++would_block_tx_;
      return CanStatus::kWouldBlock;
    }
  }
  tx_[tx_n_++] = f;
  return CanStatus::kOk;
}

CanStatus SocketCanPort::flush() {
  if (fd_ < 0) return tx_n_ ? CanStatus::kNotOpen : CanStatus::kOk;
  if (bus_state_ == BusState::kBusOff) {
    const bool had = tx_n_ > 0;
    tx_n_ = 0;
    return had ? CanStatus::kBusOff : CanStatus::kOk;
  }
  while (tx_n_ > 0) {
    can_frame cf[kBatch];
    mmsghdr msgs[kBatch];
    iovec iov[kBatch];
    std::memset(msgs, 0, sizeof msgs);
    const size_t k = tx_n_ < kBatch ? tx_n_ : kBatch;
    for (size_t i = 0; i < k; ++i) {
      cf[i] = to_kernel(tx_[i]);
      iov[i].iov_base = &cf[i];
      iov[i].iov_len = sizeof cf[i];
      msgs[i].msg_hdr.msg_iov = &iov[i];
      msgs[i].msg_hdr.msg_iovlen = 1;
    }
    const int n = ::sendmmsg(fd_, msgs, static_cast<unsigned>(k), MSG_DONTWAIT);
    if (n > 0) {
      std::memmove(tx_, tx_ + n, (tx_n_ - static_cast<size_t>(n)) * sizeof(CanFrame));
      tx_n_ -= static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS || errno == EINTR)) {
      ++would_block_tx_;
      return CanStatus::kWouldBlock;  // kept queued: retry at the next flush
    }
    tx_n_ = 0;  // a hard error (interface gone): drop the queue, report it
    tx_error_ = true;
    return CanStatus::kError;
  }
  return CanStatus::kOk;
}

CanStatus SocketCanPort::drain(const PosixMonotonicClock& clock, uint64_t timeout_us) {
  const uint64_t end = clock.now_us() + timeout_us;
  CanStatus s = flush();
  while (s == CanStatus::kWouldBlock && clock.now_us() < end) {
    const timespec pause{0, static_cast<long>(kTxRetryUs * 1000u)};
    nanosleep(&pause, nullptr);
    s = flush();
  }
  return s;
}

CanStatus SocketCanPort::write_one(const CanFrame& f) {
  const can_frame cf = to_kernel(f);
  const ssize_t n = ::write(fd_, &cf, sizeof cf);
  if (n == static_cast<ssize_t>(sizeof cf)) return CanStatus::kOk;
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS || errno == EINTR)) {
    ++would_block_tx_;
    return CanStatus::kWouldBlock;  // TX queue full: retry, not an error
  }
  return CanStatus::kError;
}

CanStatus SocketCanPort::receive(CanFrame& f) {
  if (fd_ < 0) return CanStatus::kNotOpen;
  can_frame cf{};
  if (batching_) {
    if (rx_pos_ == rx_n_) {
      if (rx_empty_) {  // drained at the last fetch: let the caller poll
        rx_empty_ = false;
        return CanStatus::kWouldBlock;
      }
      mmsghdr msgs[kBatch];
      iovec iov[kBatch];
      std::memset(msgs, 0, sizeof msgs);
      for (size_t i = 0; i < kBatch; ++i) {
        iov[i].iov_base = rx_raw_[i];
        iov[i].iov_len = sizeof rx_raw_[i];
        msgs[i].msg_hdr.msg_iov = &iov[i];
        msgs[i].msg_hdr.msg_iovlen = 1;
        msgs[i].msg_hdr.msg_control = rx_ctrl_[i];
        msgs[i].msg_hdr.msg_controllen = sizeof rx_ctrl_[i];
      }
      const int n = ::recvmmsg(fd_, msgs, kBatch, MSG_DONTWAIT, nullptr);
      rx_pos_ = rx_n_ = 0;
      if (n <= 0) {
        if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return CanStatus::kError;
        return CanStatus::kWouldBlock;
      }
      for (int i = 0; i < n; ++i) {
        if (msgs[i].msg_len != sizeof(can_frame)) return CanStatus::kError;
        note_socket_drops(msgs[i].msg_hdr);
      }
      rx_n_ = static_cast<size_t>(n);
      rx_empty_ = rx_n_ < kBatch;
    }
    std::memcpy(&cf, rx_raw_[rx_pos_++], sizeof cf);
  } else {
    iovec iov{&cf, sizeof cf};
    alignas(cmsghdr) unsigned char ctrl[kRxCtrlBytes];
    msghdr h{};
    h.msg_iov = &iov;
    h.msg_iovlen = 1;
    h.msg_control = ctrl;
    h.msg_controllen = sizeof ctrl;
    const ssize_t n = ::recvmsg(fd_, &h, MSG_DONTWAIT);
    if (n > 0) note_socket_drops(h);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return CanStatus::kWouldBlock;
      return CanStatus::kError;
    }
    if (n != static_cast<ssize_t>(sizeof cf)) return CanStatus::kError;
  }
  CanFrame out;
  out.dlc = cf.can_dlc > kCanMaxDlc ? kCanMaxDlc : cf.can_dlc;
  std::memcpy(out.data, cf.data, sizeof out.data);
  if (cf.can_id & CAN_ERR_FLAG) {
    out.flags = kCanFlagError;
    out.id = cf.can_id & CAN_ERR_MASK;
    ++error_frames_;
    if (out.id & CAN_ERR_BUSOFF) {
      bus_state_ = BusState::kBusOff;
      // A bus-off controller transmits nothing; frames still queued here
      // would go out stale after a recovery (a torque computed before the
      // fault): they are dropped, as a chip's TX buffers are aborted.
      tx_n_ = 0;
    } else if (out.id & CAN_ERR_RESTARTED) {
      bus_state_ = BusState::kErrorActive;
    } else if (out.id & CAN_ERR_CRTL) {
      const uint8_t c = cf.data[1];
      // The controller's receive FIFO overflowed (SJA1000 data overrun):
      // at least one frame is gone, how many the hardware does not say.
      if (c & CAN_ERR_CRTL_RX_OVERFLOW) ++controller_overflows_;
      if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
        bus_state_ = BusState::kErrorPassive;
      } else if (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) {
        bus_state_ = BusState::kErrorWarning;
      } else if (c & CAN_ERR_CRTL_ACTIVE) {
        bus_state_ = BusState::kErrorActive;
      }
    }
  } else if (cf.can_id & CAN_EFF_FLAG) {
    out.flags = kCanFlagExtended;
    out.id = cf.can_id & CAN_EFF_MASK;
  } else {
    out.id = cf.can_id & CAN_SFF_MASK;
  }
  if (cf.can_id & CAN_RTR_FLAG) out.flags = static_cast<uint8_t>(out.flags | kCanFlagRtr);
  f = out;
  return CanStatus::kOk;
}

bool wait_readable_until(int fd, uint64_t deadline_us, const PosixMonotonicClock& clock) {
  const uint64_t now = clock.now_us();
  const uint64_t wait_us = deadline_us > now ? deadline_us - now : 0;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(wait_us / 1000000u);
  ts.tv_nsec = static_cast<long>((wait_us % 1000000u) * 1000u);
  pollfd p{};
  p.fd = fd;
  p.events = POLLIN;
  const int r = ppoll(&p, 1, &ts, nullptr);
  return r > 0 && (p.revents & POLLIN) != 0;
}

bool wait_readable_spin(int fd, uint64_t deadline_us, const PosixMonotonicClock& clock,
                        uint32_t spin_us, bool* slept) {
  if (slept) *slept = false;
  if (spin_us > 0) {
    const uint64_t start = clock.now_us();
    uint64_t end = start + spin_us;
    if (end > deadline_us) end = deadline_us;
    pollfd p{};
    p.fd = fd;
    p.events = POLLIN;
    const timespec zero{};
    for (uint64_t now = start;; now = clock.now_us()) {
      p.revents = 0;
      const int r = ppoll(&p, 1, &zero, nullptr);
      if (r > 0 && (p.revents & POLLIN) != 0) return true;
      if (r < 0 && errno == EINTR) return false;
      if (now >= end) break;
    }
    if (clock.now_us() >= deadline_us) return false;
  }
  if (slept) *slept = true;
  return wait_readable_until(fd, deadline_us, clock);
}

int allowed_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 1;
  return CPU_COUNT(&set);
}

}  // namespace ftsmc::hal

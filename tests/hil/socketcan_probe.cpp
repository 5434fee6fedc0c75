// ftsmc-socketcan-probe: drives hal::SocketCanPort against a real CAN
// controller driver (the SJA1000 pair of vcan-run --sja1000) where vcan
// cannot go: a TX queue that fills, and a receive FIFO that overflows.
// Used by tests/hil/hil_sja1000.py, which pins it so that the kernel
// path under test is reached, and reads its one-line JSON result.
//
//   ftsmc-socketcan-probe tx --tx can0 --rx can1 --frames N [--unbatched]
//     Sends N frames (id 0x3F0, a 32-bit sequence number in bytes 0-3)
//     through SocketCanPort on --tx, as fast as it accepts them; a send()
//     or flush() that says kWouldBlock is retried later, never dropped.
//     What left the chip is checked on --tx itself: a second raw socket
//     there (4 MiB buffer) gets the driver's echo of every frame it
//     transmitted (IFF_ECHO: after TX complete, in order), and the
//     interface's tx_packets counter must grow by N. Exit 0 when every
//     frame was transmitted exactly once and in order and the port
//     reported no hard error; the JSON says how often the kernel pushed
//     back ("would_block", i.e. EAGAIN/ENOBUFS from the 10-frame queue),
//     the longest refusal, and how many frames the far side (--rx)
//     received (its own FIFO can overrun when its interrupt is late: a
//     loss at the receiver, reported, not the sender's).
//
//   ftsmc-socketcan-probe rx --tx can1 --rx can0 --frames N [--drain-every K]
//     A raw socket on --tx sends N sequence-numbered frames in sendmmsg
//     bursts of 64 (retrying on ENOBUFS); SocketCanPort (batched, as the
//     controller uses it) on --rx receives, only after every K bursts (so
//     that with K large the socket's queue overflows). Exit 0 when no frame was lost
//     silently: every gap in the sequence is covered by rx_lost() (the
//     socket's SO_RXQ_OVFL drops plus one per controller overflow error
//     frame), and without a gap rx_lost() is 0. The JSON has the counts.
//
//   --hog-cpu C [--hog-ms M] (either mode): a child at SCHED_FIFO 99 spins
//     on CPU C for M ms (300) from the start: above the interrupt threads
//     (vcan-run --sja1000 boots with threadirqs; they run at SCHED_FIFO 50)
//     of the card served there, whose interrupts then wait, as behind a
//     busy CPU. Makes the full TX queue and the FIFO overrun deterministic.
//
// Exit 1: the property failed; 2: bad arguments; 3: set-up failed.
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "ftsmc/hal/socketcan_port.hpp"

namespace {

using ftsmc::hal::CanFrame;
using ftsmc::hal::CanStatus;
using ftsmc::hal::PosixMonotonicClock;
using ftsmc::hal::SocketCanPort;

constexpr uint32_t kProbeId = 0x3F0;  // no rig node uses it
constexpr uint64_t kTimeoutUs = 20'000'000;

int raw_socket(const char* ifname, bool big_rx_buffer) {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return -1;
  can_filter f{kProbeId, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
  setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, &f, sizeof f);
  if (big_rx_buffer) {
    const int sz = 4 << 20;  // the counter must not be the one that drops
    if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &sz, sizeof sz) != 0)
      setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &sz, sizeof sz);
  }
  sockaddr_can a{};
  a.can_family = AF_CAN;
  a.can_ifindex = static_cast<int>(if_nametoindex(ifname));
  if (a.can_ifindex == 0 || bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

uint64_t if_counter(const char* ifname, const char* name) {
  char path[128];
  std::snprintf(path, sizeof path, "/sys/class/net/%s/statistics/%s", ifname, name);
  FILE* f = std::fopen(path, "r");
  unsigned long long v = 0;
  if (f != nullptr) {
    if (std::fscanf(f, "%llu", &v) != 1) v = 0;
    std::fclose(f);
  }
  return v;
}

// A CPU hog: a child at SCHED_FIFO 99 spinning on `cpu` for `ms`, above
// the interrupt threads (threadirqs: SCHED_FIFO 50) of the CAN card served
// there, so that its interrupts wait: what a busy CPU does to a real
// controller's TX-complete or receive interrupt. Returns the child's pid, or
// -1 (no privilege: SCHED_FIFO needs CAP_SYS_NICE).
pid_t start_hog(int cpu, unsigned ms) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  sched_param sp{};
  sp.sched_priority = 99;
  if (sched_setaffinity(0, sizeof set, &set) != 0 || sched_setscheduler(0, SCHED_FIFO, &sp) != 0) _exit(3);
  const PosixMonotonicClock clock;
  const uint64_t end = clock.now_us() + uint64_t{ms} * 1000u;
  while (clock.now_us() < end) {
  }
  _exit(0);
}

bool end_hog(pid_t pid) {
  if (pid <= 0) return pid == 0;
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) && WEXITSTATUS(st) == 0;
}

CanFrame seq_frame(uint32_t seq) {
  CanFrame f;
  f.id = kProbeId;
  f.dlc = 8;
  std::memcpy(f.data, &seq, sizeof seq);
  return f;
}

// Counts in-order arrivals; anything else is a gap, a duplicate or a
// reordering.
struct SeqCheck {
  uint32_t next = 0, received = 0, gaps = 0, missing = 0, out_of_order = 0;
  void see(uint32_t seq) {
    ++received;
    if (seq == next) {
      ++next;
    } else if (seq > next) {
      ++gaps;
      missing += seq - next;
      next = seq + 1;
    } else {
      ++out_of_order;  // a duplicate or an older frame
    }
  }
};

void drain_raw(int fd, SeqCheck& c) {
  can_frame cf;
  while (::recv(fd, &cf, sizeof cf, MSG_DONTWAIT) == static_cast<ssize_t>(sizeof cf)) {
    uint32_t seq;
    std::memcpy(&seq, cf.data, sizeof seq);
    c.see(seq);
  }
}

// The port under test, on the probe's id only, as the tools open theirs.
bool open_port(SocketCanPort& port, const char* ifname, bool batched) {
  port.add_filter(kProbeId);
  if (port.open(ifname) != ftsmc::hal::OpenStatus::kOk) {
    std::fprintf(stderr, "socketcan-probe: %s\n", port.message());
    return false;
  }
  port.set_batching(batched);
  return true;
}

int run_tx(const char* tx_if, const char* rx_if, uint32_t n, bool batched, int hog_cpu, unsigned hog_ms) {
  SocketCanPort port;
  if (!open_port(port, tx_if, batched)) return 3;
  const int echo = raw_socket(tx_if, true);
  const int rx = raw_socket(rx_if, true);
  if (rx < 0 || echo < 0) {
    std::fprintf(stderr, "socketcan-probe: cannot open %s/%s: %s\n", tx_if, rx_if, std::strerror(errno));
    return 3;
  }
  const uint64_t tx_packets0 = if_counter(tx_if, "tx_packets");
  const uint64_t far_over0 = if_counter(rx_if, "rx_over_errors");
  const pid_t hog = hog_cpu >= 0 ? start_hog(hog_cpu, hog_ms) : 0;
  if (hog < 0) return 3;
  const PosixMonotonicClock clock;
  const uint64_t t0 = clock.now_us();
  SeqCheck c, far;
  uint32_t queued = 0, hard_errors = 0, retries = 0;
  // The longest time the kernel kept refusing frames (from the first
  // refusal to the next accepted frame): how long a real queue can stall.
  uint64_t stall_since = 0, max_stall_us = 0;
  while ((queued < n || port.tx_pending() > 0 || c.received < queued) &&
         clock.now_us() - t0 < kTimeoutUs) {
    const uint64_t wb = port.would_block_tx();
    // Queue as many as the port takes; a refusal is retried next round.
    while (queued < n) {
      const CanStatus s = port.send(seq_frame(queued));
      if (s == CanStatus::kOk) {
        ++queued;
      } else if (s == CanStatus::kWouldBlock) {
        ++retries;
        break;
      } else {
        ++hard_errors;
        break;
      }
    }
    if (batched && port.flush() == CanStatus::kError) ++hard_errors;
    const uint64_t now = clock.now_us();
    if (port.would_block_tx() != wb) {
      if (stall_since == 0) stall_since = now;
    } else if (stall_since != 0) {
      if (now - stall_since > max_stall_us) max_stall_us = now - stall_since;
      stall_since = 0;
    }
    drain_raw(echo, c);
    drain_raw(rx, far);
    if (hard_errors) break;
  }
  const bool hog_ok = end_hog(hog);
  usleep(100000);  // the last frames' way to the receiver
  drain_raw(echo, c);
  drain_raw(rx, far);
  ::close(rx);
  ::close(echo);
  const uint64_t transmitted = if_counter(tx_if, "tx_packets") - tx_packets0;
  const bool ok = hard_errors == 0 && c.received == n && c.next == n && c.gaps == 0 &&
                  c.out_of_order == 0 && transmitted == n && hog_ok;
  std::printf(
      "{\"mode\": \"tx\", \"tx\": \"%s\", \"rx\": \"%s\", \"batched\": %s, \"frames\": %u, "
      "\"queued\": %u, \"transmitted\": %llu, \"echoed\": %u, \"gaps\": %u, \"missing\": %u, "
      "\"out_of_order\": %u, \"far_received\": %u, \"far_rx_over_errors\": %llu, "
      "\"would_block\": %llu, \"send_retries\": %u, \"max_stall_us\": %llu, \"hard_errors\": %u, "
      "\"hog_ok\": %s, \"ok\": %s}\n",
      tx_if, rx_if, batched ? "true" : "false", n, queued, static_cast<unsigned long long>(transmitted),
      c.received, c.gaps, c.missing, c.out_of_order, far.received,
      static_cast<unsigned long long>(if_counter(rx_if, "rx_over_errors") - far_over0), static_cast<unsigned long long>(port.would_block_tx()), retries,
      static_cast<unsigned long long>(max_stall_us), hard_errors, hog_ok ? "true" : "false",
      ok ? "true" : "false");
  return ok ? 0 : 1;
}

int run_rx(const char* tx_if, const char* rx_if, uint32_t n, unsigned drain_every, int hog_cpu,
           unsigned hog_ms) {
  SocketCanPort port;
  if (!open_port(port, rx_if, true)) return 3;
  const int tx = raw_socket(tx_if, false);
  if (tx < 0) {
    std::fprintf(stderr, "socketcan-probe: cannot open %s: %s\n", tx_if, std::strerror(errno));
    return 3;
  }
  constexpr unsigned kBurst = 64;
  const pid_t hog = hog_cpu >= 0 ? start_hog(hog_cpu, hog_ms) : 0;
  if (hog < 0) return 3;
  const PosixMonotonicClock clock;
  const uint64_t t0 = clock.now_us();
  SeqCheck c;
  uint32_t sent = 0, error_frames = 0, bursts = 0;
  auto drain = [&] {
    CanFrame f;
    while (port.receive(f) == CanStatus::kOk) {
      if (f.error()) {
        ++error_frames;
        continue;
      }
      uint32_t seq;
      std::memcpy(&seq, f.data, sizeof seq);
      c.see(seq);
    }
  };
  while (sent < n && clock.now_us() - t0 < kTimeoutUs) {
    can_frame cf[kBurst];
    mmsghdr m[kBurst];
    iovec io[kBurst];
    std::memset(m, 0, sizeof m);
    const unsigned k = n - sent < kBurst ? n - sent : kBurst;
    for (unsigned i = 0; i < k; ++i) {
      std::memset(&cf[i], 0, sizeof cf[i]);
      cf[i].can_id = kProbeId;
      cf[i].can_dlc = 8;
      const uint32_t seq = sent + i;
      std::memcpy(cf[i].data, &seq, sizeof seq);
      io[i].iov_base = &cf[i];
      io[i].iov_len = sizeof cf[i];
      m[i].msg_hdr.msg_iov = &io[i];
      m[i].msg_hdr.msg_iovlen = 1;
    }
    const int r = ::sendmmsg(tx, m, k, MSG_DONTWAIT);
    if (r > 0) sent += static_cast<uint32_t>(r);
    // The receiver reads only between bursts: the point is to let the
    // hardware FIFO and the socket fill.
    if (++bursts % drain_every == 0) drain();
  }
  const bool hog_ok = end_hog(hog);
  const uint64_t t1 = clock.now_us();
  while (clock.now_us() - t1 < 300000) {  // the tail
    drain();
    usleep(1000);
  }
  ::close(tx);
  const uint32_t lost = n - c.received;
  // No silent loss: whatever is missing is covered by what the port says
  // it lost; when it says nothing, nothing is missing. (Each controller
  // overflow stands for >= 1 frame, so rx_lost() can be below the number
  // missing; it is never 0 while frames are missing.)
  const bool ok = sent == n && c.out_of_order == 0 && hog_ok &&
                  (lost == 0 ? port.rx_lost() == 0 : port.rx_lost() > 0) &&
                  port.socket_drops() <= lost;
  std::printf(
      "{\"mode\": \"rx\", \"tx\": \"%s\", \"rx\": \"%s\", \"frames\": %u, \"sent\": %u, "
      "\"received\": %u, \"lost\": %u, \"gaps\": %u, \"out_of_order\": %u, \"rx_lost\": %u, "
      "\"socket_drops\": %u, \"controller_overflows\": %u, \"error_frames\": %u, \"bus_state\": "
      "\"%s\", \"ok\": %s}\n",
      tx_if, rx_if, n, sent, c.received, lost, c.gaps, c.out_of_order, port.rx_lost(),
      port.socket_drops(), port.controller_overflows(), error_frames,
      ftsmc::hal::to_string(port.bus_state()), ok ? "true" : "false");
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: ftsmc-socketcan-probe tx|rx --tx IF --rx IF --frames N [--unbatched] [--drain-every K] [--hog-cpu C [--hog-ms M]]\n");
    return 2;
  }
  const std::string mode = argv[1];
  const char* tx_if = nullptr;
  const char* rx_if = nullptr;
  long n = 0, drain_every = 1, hog_ms = 300, hog_cpu = -1;
  bool batched = true;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--tx" && i + 1 < argc) {
      tx_if = argv[++i];
    } else if (a == "--rx" && i + 1 < argc) {
      rx_if = argv[++i];
    } else if (a == "--frames" || a == "--drain-every" || a == "--hog-cpu" || a == "--hog-ms") {
      // name, where it goes, its range
      struct Num {
        const char* name;
        long* out;
        long lo, hi;
      };
      const Num nums[] = {{"--frames", &n, 1, 10000000}, {"--drain-every", &drain_every, 1, 100000},
                          {"--hog-cpu", &hog_cpu, 0, CPU_SETSIZE - 1}, {"--hog-ms", &hog_ms, 1, 10000}};
      for (const Num& k : nums) {
        if (a != k.name) continue;
        char* end = nullptr;
        const long v = i + 1 < argc ? std::strtol(argv[++i], &end, 10) : -1;
        if (end == nullptr || *end != '\0' || v < k.lo || v > k.hi) {
          std::fprintf(stderr, "socketcan-probe: %s wants %ld..%ld\n", k.name, k.lo, k.hi);
          return 2;
        }
        *k.out = v;
      }
    } else if (a == "--unbatched") {
      batched = false;
    } else {
      std::fprintf(stderr, "socketcan-probe: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  if (!tx_if || !rx_if || n == 0 || (mode != "tx" && mode != "rx")) {
    std::fprintf(stderr, "usage: ftsmc-socketcan-probe tx|rx --tx IF --rx IF --frames N [--unbatched] [--drain-every K] [--hog-cpu C [--hog-ms M]]\n");
    return 2;
  }
  const int hc = static_cast<int>(hog_cpu);
  const unsigned hm = static_cast<unsigned>(hog_ms);
  return mode == "tx" ? run_tx(tx_if, rx_if, static_cast<uint32_t>(n), batched, hc, hm)
                      : run_rx(tx_if, rx_if, static_cast<uint32_t>(n), static_cast<unsigned>(drain_every), hc, hm);
}

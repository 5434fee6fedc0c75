// Linux SocketCAN backend: a raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW) on a
// named interface, non-blocking, with kernel-side id filters and bus error
// reporting. Satisfies the CanPort contract of hal/can.hpp (and implements
// CanPortInterface for tools that pick the transport at run time).
#pragma once

#include <cstddef>
#include <cstdint>
#include <ctime>

#include <sys/socket.h>

#include "ftsmc/hal/can.hpp"

namespace ftsmc::hal {

// Why open() failed. Numbered, never renumbered.
enum class OpenStatus : uint8_t {
  kOk = 0,
  kNoCanSupport = 1,       // socket(PF_CAN) failed: the kernel has no CAN
  kNoSuchInterface = 2,    // if_nametoindex failed
  kInterfaceDown = 3,      // interface exists but is not IFF_UP
  kNameTooLong = 4,        // longer than IFNAMSIZ - 1
  kSocketError = 5,        // setsockopt/bind/fcntl failed
  kTooManyFilters = 6,
};

class PosixMonotonicClock;

class SocketCanPort final : public CanPortInterface {
 public:
  static constexpr size_t kMaxFilters = 32;

  SocketCanPort() = default;
  ~SocketCanPort();
  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;

  // Receive only these 11-bit ids (exact match) before open(); none = all.
  bool add_filter(uint32_t std_id);

  // Receive the interface's error frames (bus state, controller problems;
  // on by default) - set before open(). Off: bus_state() stays error active.
  void set_error_frames(bool on) { error_frames_on_ = on; }

  // Opens `ifname`. On failure message() names the interface and the fix.
  OpenStatus open(const char* ifname);
  void close();
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  const char* message() const { return msg_; }

  CanStatus send(const CanFrame& f) override;
  CanStatus receive(CanFrame& f) override;

  // Batched I/O (off by default). Under emulation (the VM rig) every
  // syscall and every wake-up of the other process costs tens of
  // microseconds, more than the work of a cycle (docs/benchmarks.md):
  //  - receive() fetches up to kBatch frames per recvmmsg() and hands them
  //    out one by one; after a short batch the socket was empty, so the next
  //    receive() with nothing buffered says kWouldBlock without a syscall
  //    (the caller polls the fd next, which sees anything that came since).
  //  - send() queues up to kTxQueue frames; flush() hands them to the
  //    kernel kBatch per sendmmsg(), in order. A full queue flushes by itself. The
  //    caller flushes before it sleeps. A frame the kernel refuses with
  //    EAGAIN/ENOBUFS stays queued (and send() returns kWouldBlock while the
  //    queue is full); a hard error is returned by flush() and by the next
  //    send() (once), so a caller that only sees send() still latches it.
  // The peer then gets a cycle's frames together and wakes once for them.
  static constexpr size_t kBatch = 16;
  // Frames send() keeps while the kernel pushes back. A real controller's
  // queue is 10 frames (the qdisc) plus the one in the chip; when its
  // TX-complete interrupt is late the queue refuses frames for a while
  // (tests/hil/hil_sja1000.py: up to 135 ms on the emulated SJA1000 under
  // TCG): 128 frames are 32 cycles of a drive pair's traffic at 1 kHz.
  static constexpr size_t kTxQueue = 128;
  void set_batching(bool on) { batching_ = on; }
  CanStatus flush();
  // flush() until the queue is empty, retrying every kTxRetryUs while the
  // kernel pushes back, for at most timeout_us: what a tool does before it
  // exits, so that its last frames (a quick stop, an EMCY) leave even when
  // the controller's TX queue is full (seen on the SJA1000 pair: a drive's
  // two EMCYs lost when it exited right after them). Returns the last
  // flush()'s status (kWouldBlock: the time ran out).
  CanStatus drain(const PosixMonotonicClock& clock, uint64_t timeout_us);
  size_t tx_pending() const { return tx_n_; }
  // Until when a caller that waits for frames may sleep: `deadline_us`, or,
  // while frames the kernel pushed back are queued, kTxRetryUs from now (a
  // real controller's TX-complete interrupt frees its queue within tens of
  // microseconds, long before a 1 ms poll would retry the flush).
  static constexpr uint64_t kTxRetryUs = 50;
  uint64_t wake_by_us(uint64_t now_us, uint64_t deadline_us) const {
    return tx_n_ > 0 && now_us + kTxRetryUs < deadline_us ? now_us + kTxRetryUs : deadline_us;
  }
  // Frames fetched but not yet handed out: do not sleep on the fd then.
  bool rx_pending() const { return rx_pos_ < rx_n_; }
  BusState bus_state() const override { return bus_state_; }
  // Kernel receive timestamp of the last frame (SO_TIMESTAMP is not used:
  // the monotonic clock at receive() is what the control task wants).
  uint64_t error_frames() const { return error_frames_; }
  uint64_t would_block_tx() const { return would_block_tx_; }
  // Received frames lost before receive() could hand them out
  // (hal::has_rx_lost_v: the control task latches kFramesLost when it
  // changes): the frames the socket dropped because its queue was full
  // (SO_RXQ_OVFL, exact) plus one per overflow the CAN controller reported
  // in an error frame (CAN_ERR_CRTL_RX_OVERFLOW; at least one frame each).
  // Counts from open(), wraps at 2^32.
  uint32_t rx_lost() const { return socket_drops_ + controller_overflows_; }
  uint32_t socket_drops() const { return socket_drops_; }
  uint32_t controller_overflows() const { return controller_overflows_; }

 private:
  int fd_ = -1;
  uint32_t filters_[kMaxFilters] = {};
  size_t n_filters_ = 0;
  BusState bus_state_ = BusState::kErrorActive;
  uint64_t error_frames_ = 0;
  uint64_t would_block_tx_ = 0;
  uint32_t socket_drops_ = 0;
  uint32_t controller_overflows_ = 0;
  bool error_frames_on_ = true;
  char msg_[256] = {0};
  void note_socket_drops(const msghdr& h);
  static constexpr size_t kRxCtrlBytes = CMSG_SPACE(sizeof(uint32_t));

  CanStatus write_one(const CanFrame& f);
  bool batching_ = false;
  // RX: frames fetched by the last recvmmsg, rx_pos_ .. rx_n_ - 1 not yet
  // handed out; rx_empty_ = the last fetch found the socket drained.
  unsigned char rx_raw_[kBatch][16] = {};
  alignas(cmsghdr) unsigned char rx_ctrl_[kBatch][kRxCtrlBytes] = {};
  size_t rx_n_ = 0, rx_pos_ = 0;
  bool rx_empty_ = false;
  // TX queue, in order.
  CanFrame tx_[kTxQueue];
  size_t tx_n_ = 0;
  bool tx_error_ = false;
};

// CLOCK_MONOTONIC in microseconds: satisfies the Clock contract of clock.hpp.
class PosixMonotonicClock {
 public:
  uint64_t now_us() const {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
  }
};

// Waits until `fd` is readable or the monotonic clock reaches `deadline_us`
// (ppoll: sub-millisecond timeout). Returns true when readable. EINTR
// returns false (the caller re-checks its stop flag).
bool wait_readable_until(int fd, uint64_t deadline_us, const PosixMonotonicClock& clock);

// As above, but first busy-polls the fd (ppoll with a zero timeout) for up
// to `spin_us` before it sleeps (`--spin-us` of the rig's tools). In the VM
// a sleeping process is woken by an IPI to its vCPU, which TCG turns into a
// host thread wake-up: tens of microseconds, more than a lockstep cycle's
// work. Spinning keeps the vCPU running, so a frame that comes within
// spin_us is seen without that wake-up. The cost: the vCPU (and the host
// thread behind it) is busy for up to spin_us per wait, and on one CPU a
// spinning waiter keeps the peer it waits for off the CPU until the spin
// ends (under SCHED_FIFO the peer of the same priority cannot run at all
// during it), so spinning pays only when the two sides run on different
// CPUs. spin_us = 0 is wait_readable_until. `slept` (optional) says whether
// it had to sleep (the spin did not see a frame).
bool wait_readable_spin(int fd, uint64_t deadline_us, const PosixMonotonicClock& clock,
                        uint32_t spin_us, bool* slept = nullptr);

// How many CPUs this process may run on (sched_getaffinity; 1 on error).
// The rig's tools turn --spin-us off below 2: pinned to one CPU (taskset
// -c 0 on both, or a one-vCPU guest) a waiter that spins as long as it
// waits never lets its peer run; under SCHED_FIFO measured: the controller
// never got the CPU and timed out at boot.
int allowed_cpus();

}  // namespace ftsmc::hal

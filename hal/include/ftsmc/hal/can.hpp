// The one CAN frame type used by every layer (firmware codecs, HAL backends,
// host tools) and the contract of a CAN port.
//
// A CanPort is any type with
//   CanStatus send(const CanFrame&)     non-blocking; kWouldBlock = retry later
//   CanStatus receive(CanFrame&)        non-blocking; kWouldBlock = nothing queued
//   BusState  bus_state() const         last bus state seen in an error frame
// The control task is templated on the port type (hot path chosen at compile
// time, no virtual call per frame); `is_can_port_v` checks the contract.
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

namespace ftsmc::hal {

// Flag bits of CanFrame::flags.
constexpr uint8_t kCanFlagExtended = 0x01;  // 29-bit identifier
constexpr uint8_t kCanFlagRtr = 0x02;       // remote transmission request
constexpr uint8_t kCanFlagError = 0x04;     // error frame reported by the controller/driver

constexpr uint32_t kCanStdIdMask = 0x7FFu;       // 11-bit
constexpr uint32_t kCanExtIdMask = 0x1FFFFFFFu;  // 29-bit
constexpr uint8_t kCanMaxDlc = 8;                // classic CAN

struct CanFrame {
  uint32_t id = 0;     // 11 or 29 bits (kCanFlagExtended); for error frames the error class
  uint8_t flags = 0;   // kCanFlag*
  uint8_t dlc = 0;     // 0..8
  uint8_t data[kCanMaxDlc] = {0, 0, 0, 0, 0, 0, 0, 0};

  constexpr bool extended() const { return (flags & kCanFlagExtended) != 0; }
  constexpr bool rtr() const { return (flags & kCanFlagRtr) != 0; }
  constexpr bool error() const { return (flags & kCanFlagError) != 0; }
  // A data frame with an 11-bit id: the only kind CANopen (CiA 301) uses here.
  constexpr bool is_std_data() const { return flags == 0 && id <= kCanStdIdMask && dlc <= kCanMaxDlc; }
};

// Result of a port operation. Numbered: logged and reported, never renumbered.
enum class CanStatus : uint8_t {
  kOk = 0,
  kWouldBlock = 1,     // EAGAIN/EWOULDBLOCK/ENOBUFS: queue full or empty, retry later (not an error)
  kError = 2,          // any other failure of the underlying device
  kInvalidFrame = 3,   // dlc > 8 or id out of range: refused before reaching the bus
  kNotOpen = 4,        // port not opened
  kBusOff = 5,         // controller is bus-off: nothing can be sent
};

constexpr const char* to_string(CanStatus s) {
  switch (s) {
    case CanStatus::kOk: return "ok";
    case CanStatus::kWouldBlock: return "would_block";
    case CanStatus::kError: return "error";
    case CanStatus::kInvalidFrame: return "invalid_frame";
    case CanStatus::kNotOpen: return "not_open";
    case CanStatus::kBusOff: return "bus_off";
  }
  return "unknown";
}

// ISO 11898 fault confinement state, from error frames. Numbered.
enum class BusState : uint8_t {
  kErrorActive = 0,
  kErrorWarning = 1,   // an error counter reached 96
  kErrorPassive = 2,   // an error counter reached 128
  kBusOff = 3,         // transmit error counter above 255
};

constexpr const char* to_string(BusState s) {
  switch (s) {
    case BusState::kErrorActive: return "error_active";
    case BusState::kErrorWarning: return "error_warning";
    case BusState::kErrorPassive: return "error_passive";
    case BusState::kBusOff: return "bus_off";
  }
  return "unknown";
}

constexpr bool frame_is_valid(const CanFrame& f) {
  if (f.dlc > kCanMaxDlc) return false;
  return f.extended() ? f.id <= kCanExtIdMask : f.id <= kCanStdIdMask;
}

template <class P, class = void>
struct is_can_port : std::false_type {};
template <class P>
struct is_can_port<
    P, std::void_t<decltype(std::declval<P&>().send(std::declval<const CanFrame&>())),
                   decltype(std::declval<P&>().receive(std::declval<CanFrame&>())),
                   decltype(std::declval<const P&>().bus_state())>>
    : std::bool_constant<
          std::is_same_v<decltype(std::declval<P&>().send(std::declval<const CanFrame&>())), CanStatus> &&
          std::is_same_v<decltype(std::declval<P&>().receive(std::declval<CanFrame&>())), CanStatus> &&
          std::is_same_v<decltype(std::declval<const P&>().bus_state()), BusState>> {};
template <class P>
inline constexpr bool is_can_port_v = is_can_port<P>::value;

// Optional part of the contract: `uint32_t rx_lost() const`, the number of
// received frames a port dropped before the task could read them (an ISR
// ring or a hardware FIFO that overflowed), monotonic, wrapping at 2^32.
// A port that can lose frames silently must provide it; the control task
// latches TaskFault::kFramesLost when it changes.
template <class P, class = void>
struct has_rx_lost : std::false_type {};
template <class P>
struct has_rx_lost<P, std::void_t<decltype(std::declval<const P&>().rx_lost())>>
    : std::is_same<decltype(std::declval<const P&>().rx_lost()), uint32_t> {};
template <class P>
inline constexpr bool has_rx_lost_v = has_rx_lost<P>::value;

// The same contract as a virtual interface, for slow edges (tools, tests that
// swap transports at run time). The control task never calls through it.
class CanPortInterface {
 public:
  virtual CanStatus send(const CanFrame& f) = 0;
  virtual CanStatus receive(CanFrame& f) = 0;
  virtual BusState bus_state() const = 0;

 protected:
  ~CanPortInterface() = default;
};

}  // namespace ftsmc::hal

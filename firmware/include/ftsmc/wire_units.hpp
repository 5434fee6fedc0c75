// Integer units on the wire between controller and joint drives (CiA 402
// objects, see host_sim/drive_sim/ftsmc-drive.eds). SI inside the firmware;
// these scale factors are the only place the two meet.
#pragma once

#include <cstdint>

namespace ftsmc {

struct WireUnits {
  // 0x6064 position actual value: int32 encoder counts. 2^16 counts/rev is
  // a common absolute encoder (0.096 mrad resolution).
  uint32_t encoder_cpr = 65536;
  // 0x606C velocity actual value: int32 in 1e-4 rad/s (range +/-2.1e5 rad/s).
  float velocity_lsb_radps = 1e-4f;
  // 0x6071 target torque: int16 per mille of 0x6076 motor rated torque
  // (CiA 402). Rated torque 10 N m gives 0.01 N m per LSB and +/-327 N m.
  float torque_lsb_Nm = 0.01f;
};

constexpr WireUnits kDefaultWireUnits{};

}  // namespace ftsmc

// EDS files (CiA 306) written from object dictionary tables: the joint
// drive's (object_dictionary.hpp) and the controller's (controller_od.hpp).
// Host code.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "object_dictionary.hpp"

namespace ftsmc::drive {

struct EdsDevice {
  std::vector<od::Entry> table;
  std::vector<const char*> header;  // leading comment lines
  const char* file_name = "";
  int file_version = 1;
  const char* description = "";
  const char* creation_date = "";      // mm-dd-yyyy (CiA 306)
  const char* modification_date = "";
  uint32_t vendor_id = 0;
  const char* product_name = "";
  uint32_t product_code = 0;
  uint32_t revision = 0;
  const char* order_code = "";
  bool master = false;
  std::vector<std::string> comments;
};

EdsDevice drive_eds_device();
EdsDevice controller_eds_device();

// The complete file text, byte for byte what the checked-in file holds.
std::string generate_eds(const EdsDevice& dev);
inline std::string generate_eds() { return generate_eds(drive_eds_device()); }

}  // namespace ftsmc::drive

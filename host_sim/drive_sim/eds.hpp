// EDS files (CiA 306) and the docs' object tables (docs/object-dictionary.md)
// written from object dictionary tables: the joint drive's
// (object_dictionary.hpp) and the controller's
// (firmware/include/ftsmc/task/controller_od.hpp). Host code.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "object_dictionary.hpp"

namespace ftsmc::drive {

// One table row without its storage: what the files state.
struct EdsEntry {
  uint16_t index;
  uint8_t sub;
  od::ObjectCode object;
  od::DataType type;
  od::Access access;
  bool pdo_mappable;
  uint32_t default_value;
  bool node_relative;
  const char* object_name;
  const char* name;
  const char* unit;
  bool limited;  // a write range narrower than the type: lo..hi
  int64_t lo;
  int64_t hi;
};

template <class E>
std::vector<EdsEntry> eds_entries(const canopen::od::Table<E>& t) {
  std::vector<EdsEntry> out;
  for (const E& e : t) {
    out.push_back({e.index, e.sub, e.object, e.type, e.access, e.pdo_mappable, e.default_value,
                   e.node_relative, e.object_name, e.name, e.unit, e.range.limited, e.range.lo, e.range.hi});
  }
  return out;
}

struct EdsDevice {
  std::vector<EdsEntry> table;
  std::vector<std::string> header;  // leading comment lines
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

// docs/object-dictionary.md, byte for byte: both devices' tables (every
// entry: index:sub, name, type, access, default, write range, unit).
std::string generate_object_tables();

}  // namespace ftsmc::drive

#include "eds.hpp"

#include <cstdio>
#include <cstring>
#include <vector>

#include "ftsmc/task/controller_od.hpp"
#include "object_dictionary.hpp"

namespace ftsmc::drive {

namespace {

std::string hex(uint32_t v, int digits) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%0*X", digits, v);
  return b;
}

std::string default_text(const EdsEntry& e) {
  const uint32_t v = e.default_value;
  if (e.node_relative) return "$NODEID+" + hex(v, 0);
  switch (e.type) {
    case od::DataType::kInteger8: return std::to_string(static_cast<int8_t>(v & 0xFFu));
    case od::DataType::kInteger16: return std::to_string(static_cast<int16_t>(v & 0xFFFFu));
    case od::DataType::kInteger32: return std::to_string(static_cast<int32_t>(v));
    case od::DataType::kUnsigned32: return hex(v, 8);
    case od::DataType::kReal32: {
      float f = 0.0f;
      std::memcpy(&f, &v, sizeof f);
      char b[32];
      std::snprintf(b, sizeof b, "%.9g", static_cast<double>(f));
      return b;
    }
    default: return std::to_string(v);
  }
}

void var_body(std::string& o, const EdsEntry& e) {
  o += "ObjectType=0x7\n";
  o += "DataType=" + hex(static_cast<uint16_t>(e.type), 4) + "\n";
  o += std::string("AccessType=") + od::to_eds(e.access) + "\n";
  o += "DefaultValue=" + default_text(e) + "\n";
  o += std::string("PDOMapping=") + (e.pdo_mappable ? "1" : "0") + "\n";
}

void object_list(std::string& o, const EdsDevice& dev, const char* section, bool (*pick)(uint16_t)) {
  std::vector<uint16_t> idx;
  for (const EdsEntry& e : dev.table) {
    if (pick(e.index) && (idx.empty() || idx.back() != e.index)) idx.push_back(e.index);
  }
  o += std::string("[") + section + "]\n";
  o += "SupportedObjects=" + std::to_string(idx.size()) + "\n";
  for (size_t k = 0; k < idx.size(); ++k) o += std::to_string(k + 1) + "=" + hex(idx[k], 4) + "\n";
  o += "\n";
}

bool mandatory(uint16_t i) { return i == 0x1000 || i == 0x1001 || i == 0x1018; }
bool manufacturer(uint16_t i) { return i >= 0x2000 && i <= 0x5FFF; }
bool optional_obj(uint16_t i) { return !mandatory(i) && !manufacturer(i); }

}  // namespace

std::string generate_eds(const EdsDevice& dev) {
  std::string o;
  for (const std::string& line : dev.header) o += "; " + line + "\n";
  o += "\n[FileInfo]\n";
  o += std::string("FileName=") + dev.file_name + "\nFileVersion=" + std::to_string(dev.file_version) +
       "\nFileRevision=0\nEDSVersion=4.0\n";
  o += std::string("Description=") + dev.description + "\n";
  o += std::string("CreationTime=09:00AM\nCreationDate=") + dev.creation_date + "\nCreatedBy=ftsmc\n";
  o += std::string("ModificationTime=04:00PM\nModificationDate=") + dev.modification_date +
       "\nModifiedBy=ftsmc\n";
  o += "\n[DeviceInfo]\n";
  o += "VendorName=ftsmc\n";
  o += "VendorNumber=" + hex(dev.vendor_id, 8) + "\n";
  o += std::string("ProductName=") + dev.product_name + "\n";
  o += "ProductNumber=" + hex(dev.product_code, 8) + "\n";
  o += "RevisionNumber=" + hex(dev.revision, 8) + "\n";
  o += std::string("OrderCode=") + dev.order_code + "\n";
  o += "BaudRate_10=0\nBaudRate_20=0\nBaudRate_50=0\nBaudRate_125=0\nBaudRate_250=0\n";
  o += "BaudRate_500=0\nBaudRate_800=0\nBaudRate_1000=1\n";
  o += std::string("SimpleBootUpMaster=") + (dev.master ? "1" : "0") + "\nSimpleBootUpSlave=" +
       (dev.master ? "0" : "1") + "\nGranularity=0\nDynamicChannelsSupported=0\n";
  o += "GroupMessaging=0\n";
  int rx = 0, tx = 0;
  for (const EdsEntry& e : dev.table) {
    if (e.sub != 0) continue;
    if (e.index >= 0x1400 && e.index <= 0x15FF) ++rx;
    if (e.index >= 0x1800 && e.index <= 0x19FF) ++tx;
  }
  o += "NrOfRXPDO=" + std::to_string(rx) + "\nNrOfTXPDO=" + std::to_string(tx) + "\n";
  o += "LSS_Supported=0\n";
  o += "\n[DummyUsage]\n";
  for (int k = 1; k <= 7; ++k) o += "Dummy000" + std::to_string(k) + "=0\n";
  o += "\n[Comments]\nLines=" + std::to_string(dev.comments.size()) + "\n";
  for (size_t k = 0; k < dev.comments.size(); ++k) {
    o += "Line" + std::to_string(k + 1) + "=" + dev.comments[k] + "\n";
  }
  o += "\n";
  object_list(o, dev, "MandatoryObjects", mandatory);
  object_list(o, dev, "OptionalObjects", optional_obj);
  object_list(o, dev, "ManufacturerObjects", manufacturer);
  for (size_t k = 0; k < dev.table.size(); ++k) {
    const EdsEntry& e = dev.table[k];
    if (e.object == od::ObjectCode::kVar) {
      o += "[" + hex(e.index, 4).substr(2) + "]\n";
      o += std::string("ParameterName=") + e.name + "\n";
      var_body(o, e);
      o += "\n";
      continue;
    }
    if (e.sub == 0) {
      int n = 0;
      for (const EdsEntry& s : dev.table) n += s.index == e.index ? 1 : 0;
      o += "[" + hex(e.index, 4).substr(2) + "]\n";
      o += std::string("ParameterName=") + e.object_name + "\n";
      o += "ObjectType=" + hex(static_cast<uint8_t>(e.object), 1) + "\n";
      o += "SubNumber=" + std::to_string(n) + "\n\n";
    }
    char sub[8];
    std::snprintf(sub, sizeof sub, "%X", e.sub);
    o += "[" + hex(e.index, 4).substr(2) + "sub" + sub + "]\n";
    o += std::string("ParameterName=") + e.name + "\n";
    var_body(o, e);
    o += "\n";
  }
  while (o.size() > 1 && o[o.size() - 1] == '\n' && o[o.size() - 2] == '\n') o.pop_back();
  return o;
}

EdsDevice drive_eds_device() {
  EdsDevice d;
  d.table = eds_entries(od::kDictionary);
  d.header = {
      "ftsmc joint drive (simulated by ftsmc-drive-sim): CiA 402 servo drive,",
      "cyclic synchronous torque mode only. Fixed PDO mapping (docs/hil.md).",
      "GENERATED by ftsmc-eds-gen from host_sim/drive_sim/object_dictionary.hpp:",
      "edit the table, then `cmake --build build/default --target update-eds`.",
      "Units: 0x6064 encoder counts (65536/rev), 0x606C 1e-4 rad/s,",
      "0x6071/0x6072/0x6077 per mille of 0x6076 = 10000 mN m (0.01 N m per LSB).",
      "0x6060 accepts 10 (CST) and 0 (no mode, no torque); others abort 0x06090030.",
      "0x6040 over SDO acts at once; over RPDO1 at the next SYNC.",
      "$NODEID defaults (COB-IDs) are the node id plus the predefined connection set base."};
  d.file_name = "ftsmc-drive.eds";
  d.file_version = 2;
  d.description = "ftsmc simulated two-link joint drive (CiA 402 CST)";
  d.creation_date = "11-02-2026";
  d.modification_date = "12-15-2026";
  d.vendor_id = od::kVendorId;
  d.product_name = "ftsmc-drive-sim";
  d.product_code = od::kProductCode;
  d.revision = od::kRevision;
  d.order_code = "ftsmc-drive";
  d.master = false;
  d.comments = {
      "Expedited SDO only; segmented/block transfers are aborted (0x05040001).",
      "EMCY: 0x0000 error reset, 0x8100 NMT, 0x8130 heartbeat lost, 0x8240 SYNC length, "
      "0x8250 command watchdog, 0x8400 velocity limit, 0x8611 position limit.",
      "TPDO2 (statusword) is sent at every SYNC right after TPDO1."};
  return d;
}

EdsDevice controller_eds_device() {
  const ControlConfig cfg;  // the values the table's defaults come from
  const std::string n = std::to_string(cfg.telemetry_divider);
  const std::string half = std::to_string(cfg.telemetry_divider / 2);
  EdsDevice d;
  d.table = eds_entries(task::od::kDictionary);
  d.header = {
      "ftsmc controller (ftsmc-controller / the MCU image), node 127: NMT master, SYNC",
      "producer, heartbeat producer and consumer, and the PDOs it exchanges with the two",
      "joint drives, plus its telemetry TPDOs (firmware/include/ftsmc/task/telemetry.hpp).",
      "GENERATED by ftsmc-eds-gen from firmware/include/ftsmc/task/controller_od.hpp:",
      "edit the table, then `cmake --build build/default --target update-eds`.",
      "The controller is the master; in service mode (--service) it serves the motion objects",
      "0x2000, 0x2001, 0x2100, 0x2101 by expedited SDO (docs/motion.md). Values are its defaults",
      "(--rate-hz " + std::to_string(cfg.rate_hz) + ", drives " + std::to_string(cfg.node_id[0]) + " and " +
          std::to_string(cfg.node_id[1]) + ", --telemetry-divider " + n + "); read them as a DCF."};
  d.file_name = "ftsmc-controller.eds";
  d.file_version = 1;
  d.description = "ftsmc two-link arm controller (CiA 301 master, CiA 402 CST client)";
  d.creation_date = "12-15-2026";
  d.modification_date = "12-15-2026";
  d.vendor_id = od::kVendorId;
  d.product_name = "ftsmc-controller";
  d.product_code = task::od::kProductCode;
  d.revision = od::kRevision;
  d.order_code = "ftsmc-controller";
  d.master = true;
  d.comments = {
      "No SDO server: the object values are the controller's configuration (a DCF).",
      "RPDO1..4 receive the drives' TPDO1 (position, velocity) and TPDO2 (statusword).",
      "TPDO1/2 go to the drives' RPDO1 once per cycle, after both feedback sets arrived.",
      "TPDO3/4 are the telemetry: every " + n + " completed cycles, TPDO3 at cycle k with k % " + n +
          " == 0, TPDO4 at k % " + n + " == " + half +
          " (while no cycle is skipped), and TPDO4 at once when a fault latches."};
  return d;
}

namespace {

const char* type_name(od::DataType t) {
  switch (t) {
    case od::DataType::kInteger8: return "INTEGER8";
    case od::DataType::kInteger16: return "INTEGER16";
    case od::DataType::kInteger32: return "INTEGER32";
    case od::DataType::kUnsigned8: return "UNSIGNED8";
    case od::DataType::kUnsigned16: return "UNSIGNED16";
    case od::DataType::kUnsigned32: return "UNSIGNED32";
    case od::DataType::kBoolean: return "BOOLEAN";
    case od::DataType::kReal32: return "REAL32";
  }
  return "?";
}

std::string range_text(const EdsEntry& e) {
  if (!e.limited) return "";
  const auto v = [&](int64_t x) {
    return e.type == od::DataType::kUnsigned32 ? hex(static_cast<uint32_t>(x), 8) : std::to_string(x);
  };
  return e.lo == e.hi ? v(e.lo) + " only" : v(e.lo) + "..." + v(e.hi);
}

// A table cell: '|' escaped.
std::string cell(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '|') o += '\\';
    o += c;
  }
  return o;
}

void markdown_table(std::string& o, const EdsDevice& dev) {
  o += "| index:sub | name | type | access | PDO | default | write range | unit |\n";
  o += "|---|---|---|---|---|---|---|---|\n";
  for (const EdsEntry& e : dev.table) {
    char idx[16];
    std::snprintf(idx, sizeof idx, "0x%04X:%u", e.index, e.sub);
    std::string name = e.name;
    if (e.object != od::ObjectCode::kVar) name = std::string(e.object_name) + ": " + e.name;
    std::string def = default_text(e);
    if (def.rfind("$NODEID+", 0) == 0) def = "node id + " + def.substr(8);
    o += std::string("| ") + idx + " | " + cell(name) + " | " + type_name(e.type) + " | " + od::to_eds(e.access) +
         " | " + (e.pdo_mappable ? "yes" : "") + " | " + cell(def) + " | " + cell(range_text(e)) + " | " +
         cell(e.unit) + " |\n";
  }
}

}  // namespace

std::string generate_object_tables() {
  std::string o;
  o += "# Object dictionaries\n\n";
  o += "GENERATED by `ftsmc-eds-gen --markdown` from the object dictionary tables,\n";
  o += "`host_sim/drive_sim/object_dictionary.hpp` (the joint drive) and\n";
  o += "`firmware/include/ftsmc/task/controller_od.hpp` (the controller): edit a table,\n";
  o += "then `cmake --build build/default --target update-eds` (which also writes\n";
  o += "both EDS files); the unit test `ObjectDictionaryDocs.FileOnDiskIsTheGeneratorOutput`\n";
  o += "fails while this file is stale. What the objects do: [hil.md](hil.md#object-dictionaries-eds-files-and-what-is-supported).\n\n";
  o += "Defaults are raw values of the type (\"node id +\": plus the node id, the predefined\n";
  o += "connection set). A write outside the write range aborts 0x06090030; no range: the\n";
  o += "whole type.\n\n";
  o += "## Joint drive (ftsmc-drive.eds, nodes 1 and 2)\n\n";
  markdown_table(o, drive_eds_device());
  o += "\n## Controller (ftsmc-controller.eds, node 127)\n\n";
  o += "The controller's SDO server (expedited, `ftsmc-controller --service`; docs/motion.md) serves\n";
  o += "this table: the motion objects 0x2000, 0x2001, 0x2100 and 0x2101 are read and written through it,\n";
  o += "the process-data and telemetry objects read as their defaults. The configuration objects read\n";
  o += "their defaults from `ControlConfig{}`.\n\n";
  markdown_table(o, controller_eds_device());
  return o;
}

}  // namespace ftsmc::drive

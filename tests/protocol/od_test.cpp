// The generic object dictionary (firmware/include/ftsmc/canopen/od.hpp) on
// a small table of its own, the drive's defaults stated once, and the docs'
// generated object tables.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "drive_core.hpp"
#include "eds.hpp"
#include "ftsmc/canopen/od.hpp"
#include "ftsmc/task/controller_od.hpp"

using namespace ftsmc;
using namespace ftsmc::canopen;

namespace {

struct Toy {
  uint16_t period_ms = 100;
  int8_t mode = 0;
  int16_t torque = 0;
  uint32_t writes_seen = 0;  // by the accessor
};
struct ToyCtx {
  uint32_t computed = 0x12345678u;
};

uint32_t read_computed(const ToyCtx& c, const Toy&) { return c.computed; }
// Stores even values only: an accessor's own rule after the range.
uint32_t write_even(ToyCtx&, Toy& t, uint32_t raw) {
  if (raw % 2 != 0) return kSdoAbortRange;
  t.period_ms = static_cast<uint16_t>(raw);
  ++t.writes_seen;
  return 0;
}

using E = od::Entry<Toy, ToyCtx>;
using DT = od::DataType;
using AC = od::Access;
using OC = od::ObjectCode;
// clang-format off
constexpr E kToyRows[] = {
  {0x1000, 0, OC::kVar, DT::kUnsigned32, AC::kConst, false, 0xCAFEu, false, "Const", "Const"},
  {0x2000, 0, OC::kVar, DT::kUnsigned16, AC::kRw, false, 100, false, "Period", "Period", "ms", &Toy::period_ms, od::range(10, 1000)},
  {0x2001, 0, OC::kVar, DT::kInteger8, AC::kRw, false, 0, false, "Mode", "Mode", "", &Toy::mode, od::range(-3, 3)},
  {0x2002, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 2, false, "Arr", "Highest sub-index supported"},
  {0x2002, 1, OC::kArray, DT::kInteger16, AC::kRw, true, 0, false, "Arr", "Torque", "", &Toy::torque},
  {0x2002, 2, OC::kArray, DT::kUnsigned32, AC::kRo, false, 0, false, "Arr", "Computed", "", E::StorageType{&read_computed}},
  {0x2003, 0, OC::kVar, DT::kUnsigned16, AC::kRw, false, 100, false, "Even", "Even", "", E::StorageType{&Toy::period_ms, &write_even}},
  {0x2004, 0, OC::kVar, DT::kUnsigned16, AC::kWo, false, 0, false, "Wo", "Wo", "", &Toy::period_ms},
  {0x2005, 0, OC::kVar, DT::kUnsigned8, AC::kRw, false, 7, false, "Fixed", "Fixed", "", {}, od::only(7)},
};
// clang-format on
constexpr od::Table<E> kToy = od::table(kToyRows);
static_assert(kToy.well_formed(), "the toy table is well formed");

struct Served {
  ToyCtx ctx;
  Toy state;
  uint32_t down(uint16_t index, uint8_t sub, uint32_t value, uint8_t size) {
    return od::download(kToy, ctx, state, index, sub, value, size);
  }
  od::UploadResult up(uint16_t index, uint8_t sub) { return od::upload(kToy, ctx, state, 5, index, sub); }
};

}  // namespace

TEST(ObjectDictionary, AMissingObjectOrSubIndexAbortsWithItsOwnCode) {
  Served s;
  EXPECT_EQ(s.up(0x3000, 0).abort, kSdoAbortNoObject);
  EXPECT_EQ(s.up(0x2002, 3).abort, kSdoAbortNoSubindex);
  EXPECT_EQ(s.down(0x3000, 0, 1, 1), kSdoAbortNoObject);
  EXPECT_EQ(s.down(0x2000, 1, 1, 2), kSdoAbortNoSubindex);
}

// find() is a binary search over the (index, sub) order: every row of both
// real tables is found at its own place, and a pair between two rows, before
// the first or after the last is not. Catches a search that skips rows
// (an off-by-one in the bounds) or relies on an order the tables lack.
template <class T>
void expect_find_exact(const T& t) {
  for (size_t k = 0; k < t.size; ++k) {
    const auto& e = t.rows[k];
    EXPECT_EQ(t.find(e.index, e.sub), &t.rows[k]) << std::hex << e.index << ":" << int{e.sub};
    if (e.sub < 0xFF && (k + 1 == t.size || t.rows[k + 1].index != e.index || t.rows[k + 1].sub != e.sub + 1)) {
      EXPECT_EQ(t.find(e.index, static_cast<uint8_t>(e.sub + 1)), nullptr) << std::hex << e.index;
    }
  }
  EXPECT_EQ(t.find(0x0000, 0), nullptr);
  EXPECT_EQ(t.find(0xFFFF, 0xFF), nullptr);
}

TEST(ObjectDictionary, FindLocatesEveryRowOfTheRealTablesAndNothingBetweenThem) {
  expect_find_exact(task::od::kDictionary);
  expect_find_exact(drive::od::kDictionary);
  expect_find_exact(kToy);
}

TEST(ObjectDictionary, AccessAndSizeAreCheckedBeforeTheValue) {
  Served s;
  EXPECT_EQ(s.down(0x1000, 0, 0xCAFEu, 4), kSdoAbortReadOnly);
  EXPECT_EQ(s.down(0x2002, 2, 0, 4), kSdoAbortReadOnly);
  EXPECT_EQ(s.up(0x2004, 0).abort, kSdoAbortWriteOnly);
  // A 4-byte write of a 2-byte object: length, even though the value is in range.
  EXPECT_EQ(s.down(0x2000, 0, 200, 4), kSdoAbortLength);
  EXPECT_EQ(s.state.period_ms, 100);
}

// The range bounds both sides; values on the bounds are accepted.
TEST(ObjectDictionary, AWriteOutsideTheRangeAbortsAndLeavesTheValue) {
  Served s;
  EXPECT_EQ(s.down(0x2000, 0, 9, 2), kSdoAbortRange);
  EXPECT_EQ(s.down(0x2000, 0, 1001, 2), kSdoAbortRange);
  EXPECT_EQ(s.state.period_ms, 100);
  EXPECT_EQ(s.down(0x2000, 0, 10, 2), 0u);
  EXPECT_EQ(s.state.period_ms, 10);
  EXPECT_EQ(s.down(0x2000, 0, 1000, 2), 0u);
  EXPECT_EQ(s.up(0x2000, 0).value, 1000u);
  EXPECT_EQ(s.up(0x2000, 0).size, 2u);
  // Signed: the raw byte 0xFD is -3 (in range), 0xFC is -4 (not).
  EXPECT_EQ(s.down(0x2001, 0, 0xFDu, 1), 0u);
  EXPECT_EQ(s.state.mode, -3);
  EXPECT_EQ(s.down(0x2001, 0, 0xFCu, 1), kSdoAbortRange);
  EXPECT_EQ(s.down(0x2001, 0, 4, 1), kSdoAbortRange);
  EXPECT_EQ(s.state.mode, -3);
  // A read returns the raw bits of the type, not the sign-extended word.
  EXPECT_EQ(s.up(0x2001, 0).value, 0xFDu);
  // A constant that is rw by the standard accepts its value only.
  EXPECT_EQ(s.down(0x2005, 0, 7, 1), 0u);
  EXPECT_EQ(s.down(0x2005, 0, 8, 1), kSdoAbortRange);
  EXPECT_EQ(s.up(0x2005, 0).value, 7u);
}

TEST(ObjectDictionary, MembersAndAccessorsAreWhereTheValuesLive) {
  Served s;
  EXPECT_EQ(s.down(0x2002, 1, 0x8000u, 2), 0u);  // INTEGER16 -32768: the whole type
  EXPECT_EQ(s.state.torque, -32768);
  EXPECT_EQ(s.up(0x2002, 1).value, 0x8000u);
  EXPECT_EQ(s.up(0x2002, 2).value, 0x12345678u);
  s.ctx.computed = 42;
  EXPECT_EQ(s.up(0x2002, 2).value, 42u);
  // The write accessor runs after the range and may refuse.
  EXPECT_EQ(s.down(0x2003, 0, 33, 2), kSdoAbortRange);
  EXPECT_EQ(s.state.writes_seen, 0u);
  EXPECT_EQ(s.down(0x2003, 0, 32, 2), 0u);
  EXPECT_EQ(s.state.writes_seen, 1u);
  EXPECT_EQ(s.up(0x2000, 0).value, 32u);  // the same member as 0x2000
  EXPECT_EQ(s.up(0x1000, 0).value, 0xCAFEu);
}

// A table that breaks a rule is refused at compile time; here at run time
// through the same function.
TEST(ObjectDictionary, WellFormedRefusesABadTable) {
  const E unordered[] = {kToyRows[1], kToyRows[0]};
  EXPECT_FALSE(od::table(unordered).well_formed());
  // A range wider than the member holds (INTEGER8 member, UNSIGNED16 range).
  const E wide[] = {{0x2001, 0, OC::kVar, DT::kUnsigned16, AC::kRw, false, 0, false, "M", "M", "", &Toy::mode}};
  EXPECT_FALSE(od::table(wide).well_formed());
  // rw, no storage, and the range admits more than the default: a write would be lost.
  const E lost[] = {{0x2005, 0, OC::kVar, DT::kUnsigned8, AC::kRw, false, 7, false, "F", "F", "", {}, od::range(7, 8)}};
  EXPECT_FALSE(od::table(lost).well_formed());
  const E sub0[] = {{0x2002, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 2, false, "A", "A"},
                    {0x2002, 1, OC::kArray, DT::kUnsigned8, AC::kRo, false, 0, false, "A", "A1"}};
  EXPECT_FALSE(od::table(sub0).well_formed());
}

// The drive's power-on configuration is read from the table; the SYNC
// period default also equals the one ftsmc-drive-sim derives from the
// default rate.
TEST(DriveConfigDefaults, AreTheObjectDictionaryDefaults) {
  const drive::DriveConfig cfg;
  namespace dod = drive::od;
  EXPECT_EQ(cfg.sync_period_us, dod::find(0x1006, 0)->default_value);
  EXPECT_EQ(cfg.sync_period_us, drive::sync_period_us_for(cfg.rate_hz));
  EXPECT_EQ(cfg.heartbeat_period_ms, dod::find(0x1017, 0)->default_value);
  EXPECT_EQ((uint32_t{cfg.controller_node_id} << 16) | cfg.controller_heartbeat_timeout_ms,
            dod::find(0x1016, 1)->default_value);
  EXPECT_EQ(cfg.controller_node_id, ControlConfig{}.own_node_id);
  EXPECT_DOUBLE_EQ(cfg.torque_limit_Nm, 300.0);
}

// One source of truth: docs/object-dictionary.md is what the generator
// writes from both tables (regenerate with --target update-eds).
TEST(ObjectDictionaryDocs, FileOnDiskIsTheGeneratorOutput) {
  std::ifstream in(FTSMC_DOCS_OD, std::ios::binary);
  ASSERT_TRUE(in.good()) << FTSMC_DOCS_OD;
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), drive::generate_object_tables())
      << "docs/object-dictionary.md is stale: run cmake --build build/default --target update-eds";
}

// The generated tables have one row per entry of each table.
TEST(ObjectDictionaryDocs, EveryEntryOfBothTablesHasARow) {
  const std::string text = drive::generate_object_tables();
  const auto rows_for = [&](auto dictionary, const char* heading) {
    const size_t from = text.find(heading);
    EXPECT_NE(from, std::string::npos) << heading;
    for (const auto& e : dictionary) {
      char key[24];
      std::snprintf(key, sizeof key, "| 0x%04X:%u | ", e.index, e.sub);
      const size_t at = text.find(key, from);
      EXPECT_NE(at, std::string::npos) << key << " under " << heading;
    }
  };
  rows_for(drive::od::kDictionary, "## Joint drive");
  rows_for(task::od::kDictionary, "## Controller");
}

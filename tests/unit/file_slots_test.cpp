// The host's file backend of the record store (hal/posix/file_slots.hpp),
// through the configuration record of firmware/include/ftsmc/motion/config.hpp:
// what `ftsmc-controller --store FILE` keeps across a restart, and what it
// does with a file that is missing, damaged, foreign or not writable.
#include "ftsmc/hal/posix/file_slots.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <string>
#include <vector>

#include "ftsmc/motion/config.hpp"

namespace ftsmc {
namespace {

// A slot holds a header and the configuration, rounded up as a flash page
// would be.
constexpr size_t kSlot = 256;
static_assert(kSlot >= hal::kRecordHeaderBytes + motion::kConfigBytes, "the record fits a slot");
using Slots = hal::posix::FileSlots<kSlot>;
using Store = hal::RecordStore<Slots>;

motion::Config edited(float v) {
  motion::Config c = motion::kDefaultConfig;
  c.law.v = v;
  c.limits.torque_limit_Nm = 20.0f;
  return c;
}

class FileSlotsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/ftsmc-file-slots-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    path_ = dir_ + "/config.rec";
  }
  void TearDown() override {
    std::remove(path_.c_str());
    ::rmdir(dir_.c_str());
  }
  std::vector<uint8_t> file() const {
    std::ifstream in(path_, std::ios::binary);
    return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  void write_file(const std::vector<uint8_t>& b) const {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  }
  // A fresh backend and store on the same file: what a restarted process sees.
  motion::LoadReport load_after_restart(motion::Config& out) const {
    Slots slots(path_);
    Store store(slots, motion::kConfigVersion);
    return motion::load(store, out);
  }

  // One process storing configurations with these v in turn, each saved.
  void store_in_turn(std::initializer_list<float> vs) const {
    Slots slots(path_);
    Store store(slots, motion::kConfigVersion);
    for (float v : vs) ASSERT_EQ(motion::store(store, edited(v)).storage, hal::StorageStatus::kOk) << v;
  }

  std::string dir_, path_;
};


// Catches: a backend that keeps the record in memory only, or writes it at
// the wrong offset (the restarted store would read the defaults).
TEST_F(FileSlotsTest, AStoredConfigurationIsWhatTheNextProcessLoads) {
  {
    Slots slots(path_);
    Store store(slots, motion::kConfigVersion);
    const motion::StoreReport r = motion::store(store, edited(23.0f));
    ASSERT_TRUE(r.written);
    ASSERT_EQ(r.storage, hal::StorageStatus::kOk);
  }
  EXPECT_EQ(file().size(), kSlot);  // only slot 0 was written
  motion::Config got;
  const motion::LoadReport lr = load_after_restart(got);
  EXPECT_EQ(lr.source, motion::ConfigSource::kStored);
  EXPECT_EQ(got.law.v, 23.0f);
  EXPECT_EQ(got.limits.torque_limit_Nm, 20.0f);
}

// Catches: a missing file treated as a backend failure (the controller
// would refuse to start on a fresh machine) or as a record.
TEST_F(FileSlotsTest, AMissingFileIsEmptyStorageAndGivesTheDefaults) {
  motion::Config got = edited(30.0f);
  const motion::LoadReport lr = load_after_restart(got);
  EXPECT_EQ(lr.source, motion::ConfigSource::kDefaultsEmpty);
  EXPECT_EQ(lr.storage, hal::StorageStatus::kEmpty);
  EXPECT_EQ(got.law.v, motion::kDefaultConfig.law.v);
}

// Catches: a payload byte changed on disk accepted as configuration.
TEST_F(FileSlotsTest, AByteChangedInTheOnlyRecordIsCorruptAndGivesTheDefaults) {
  ASSERT_NO_FATAL_FAILURE(store_in_turn({23.0f}));
  std::vector<uint8_t> b = file();
  b[hal::kRecordHeaderBytes + 5] ^= 0x01u;
  write_file(b);
  motion::Config got;
  const motion::LoadReport lr = load_after_restart(got);
  EXPECT_EQ(lr.source, motion::ConfigSource::kDefaultsCorrupt);
  EXPECT_EQ(got.law.v, motion::kDefaultConfig.law.v);
}

// Catches: a second save that overwrites the slot holding the current record
// (a damaged newest record would then leave nothing), or a load that does
// not fall back to the older valid slot.
TEST_F(FileSlotsTest, ADamagedNewestRecordFallsBackToThePreviousOne) {
  ASSERT_NO_FATAL_FAILURE(store_in_turn({23.0f, 25.0f}));
  std::vector<uint8_t> b = file();
  ASSERT_EQ(b.size(), 2 * kSlot);
  motion::Config got;
  ASSERT_EQ(load_after_restart(got).source, motion::ConfigSource::kStored);
  EXPECT_EQ(got.law.v, 25.0f);
  b[kSlot + hal::kRecordHeaderBytes] ^= 0x80u;  // the newest is in slot 1
  write_file(b);
  EXPECT_EQ(load_after_restart(got).source, motion::ConfigSource::kStored);
  EXPECT_EQ(got.law.v, 23.0f);
}

// Catches: the end of a short file treated as an I/O error instead of
// erased bytes (a file cut by a power loss would then read as a broken
// store, kDefaultsBackendFailed, not as a damaged record), and a load that
// gives up on the older record when the newer one was cut.
TEST_F(FileSlotsTest, AFileCutShortReadsAsErasedPastItsEnd) {
  ASSERT_NO_FATAL_FAILURE(store_in_turn({23.0f, 25.0f}));
  ASSERT_EQ(::truncate(path_.c_str(), static_cast<off_t>(kSlot + 8)), 0);  // half of slot 1's header
  motion::Config got;
  EXPECT_EQ(load_after_restart(got).source, motion::ConfigSource::kStored);
  EXPECT_EQ(got.law.v, 23.0f);
  ASSERT_EQ(::truncate(path_.c_str(), 8), 0);  // half of slot 0's header, slot 1 gone
  const motion::LoadReport lr = load_after_restart(got);
  EXPECT_EQ(lr.source, motion::ConfigSource::kDefaultsCorrupt);
  EXPECT_EQ(lr.storage, hal::StorageStatus::kCorrupt);
}

// Catches: another program's file taken for a damaged record of ours or,
// worse, for a record.
TEST_F(FileSlotsTest, AForeignFileIsReportedForeignAndGivesTheDefaults) {
  const char text[] = "# some other tool's settings\nv = 40\n";
  write_file(std::vector<uint8_t>(text, text + sizeof text - 1));
  motion::Config got;
  const motion::LoadReport lr = load_after_restart(got);
  EXPECT_EQ(lr.source, motion::ConfigSource::kDefaultsForeign);
  EXPECT_EQ(got.law.v, motion::kDefaultConfig.law.v);
}

// Catches: a failed write reported as stored (0x1010 would answer success
// and the setting would be gone after a restart).
TEST_F(FileSlotsTest, AStoreToAPathThatCannotBeWrittenFailsAsABackendError) {
  Slots slots(dir_ + "/no-such-dir/config.rec");
  Store store(slots, motion::kConfigVersion);
  const motion::StoreReport r = motion::store(store, edited(23.0f));
  EXPECT_TRUE(r.written);
  EXPECT_EQ(r.storage, hal::StorageStatus::kBackendFailed);
}

// Catches: a directory (or any non-file) read as erased storage: the
// controller would run on defaults without saying that its store is broken.
TEST_F(FileSlotsTest, APathThatIsADirectoryIsABackendFailureNotEmptyStorage) {
  Slots slots(dir_);
  Store store(slots, motion::kConfigVersion);
  motion::Config got;
  const motion::LoadReport lr = motion::load(store, got);
  EXPECT_EQ(lr.source, motion::ConfigSource::kDefaultsBackendFailed);
  EXPECT_EQ(motion::store(store, edited(23.0f)).storage, hal::StorageStatus::kBackendFailed);
}

// Catches: program() that overwrites instead of clearing bits: flash cannot
// set a bit without an erase, and the record store's power-loss rule
// assumes the same of every backend.
TEST_F(FileSlotsTest, ProgramClearsBitsOnlyLikeFlash) {
  Slots slots(path_);
  ASSERT_TRUE(slots.erase(0));
  const uint8_t a[2] = {0xF0u, 0x3Cu};
  const uint8_t b[2] = {0x0Fu, 0xFFu};
  ASSERT_TRUE(slots.program(0, 10, a, 2));
  ASSERT_TRUE(slots.program(0, 10, b, 2));
  uint8_t got[4] = {};
  ASSERT_TRUE(slots.read(0, 9, got, 4));
  EXPECT_EQ(got[0], 0xFFu);
  EXPECT_EQ(got[1], 0x00u);
  EXPECT_EQ(got[2], 0x3Cu);
  EXPECT_EQ(got[3], 0xFFu);
  EXPECT_FALSE(slots.read(2, 0, got, 1));            // no third slot
  EXPECT_FALSE(slots.program(0, kSlot - 1, a, 2));   // past the slot's end
}

}  // namespace
}  // namespace ftsmc

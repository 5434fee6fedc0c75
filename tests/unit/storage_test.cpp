// hal/storage.hpp: the checksummed A/B record store over the in-memory
// backend (flash semantics: erase to 0xFF, program clears bits).
#include "ftsmc/hal/storage.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <vector>

namespace {

using namespace ftsmc::hal;

constexpr uint16_t kVersion = 3;
using Slots = MemorySlots<kRecordHeaderBytes + 64>;

std::vector<uint8_t> pattern(size_t n, uint8_t seed) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>(seed + 7 * i);
  return v;
}

std::vector<uint8_t> load(RecordStore<Slots>& s, StorageStatus& st) {
  uint8_t buf[64] = {};
  size_t len = 99;
  st = s.load(buf, sizeof(buf), len);
  return std::vector<uint8_t>(buf, buf + len);
}

TEST(StorageCrc, Crc32GivesTheIeeeCheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const uint8_t*>(s), 9), 0xCBF43926u);  // the catalogue's check value
  // Chaining two calls equals one call over the whole.
  EXPECT_EQ(crc32(reinterpret_cast<const uint8_t*>(s) + 4, 5, crc32(reinterpret_cast<const uint8_t*>(s), 4)),
            0xCBF43926u);
  static_assert(crc32(nullptr, 0) == 0u, "usable at compile time");
}

TEST(RecordStore, ErasedStorageIsEmptyAndGivesNoRecord) {
  Slots slots;
  RecordStore<Slots> store(slots, kVersion);
  StorageStatus st;
  EXPECT_TRUE(load(store, st).empty());
  EXPECT_EQ(st, StorageStatus::kEmpty);
}

TEST(RecordStore, ASavedRecordLoadsBackByteForByteAtEveryLength) {
  for (size_t n : {size_t{0}, size_t{1}, size_t{31}, size_t{32}, size_t{33}, size_t{64}}) {
    Slots slots;
    RecordStore<Slots> store(slots, kVersion);
    const std::vector<uint8_t> p = pattern(n, static_cast<uint8_t>(n));
    ASSERT_EQ(store.save(p.data(), n), StorageStatus::kOk) << n;
    StorageStatus st;
    EXPECT_EQ(load(store, st), p) << n;
    EXPECT_EQ(st, StorageStatus::kOk);
  }
}

TEST(RecordStore, SavesAlternateSlotsAndKeepThePreviousRecord) {
  Slots slots;
  RecordStore<Slots> store(slots, kVersion);
  for (uint8_t k = 0; k < 5; ++k) {
    const std::vector<uint8_t> p = pattern(10, k);
    ASSERT_EQ(store.save(p.data(), p.size()), StorageStatus::kOk);
    StorageStatus st;
    EXPECT_EQ(load(store, st), p);
    // Both slots valid from the second save on: the other one is the previous record.
    EXPECT_EQ(store.slot_status(k % 2), StorageStatus::kOk);
    EXPECT_EQ(store.slot_status((k + 1) % 2), k == 0 ? StorageStatus::kEmpty : StorageStatus::kOk);
  }
}

TEST(RecordStore, ACorruptedNewestRecordFallsBackToThePreviousThenToDefaults) {
  Slots slots;
  RecordStore<Slots> store(slots, kVersion);
  const std::vector<uint8_t> a = pattern(20, 1), b = pattern(20, 2);
  ASSERT_EQ(store.save(a.data(), a.size()), StorageStatus::kOk);  // slot 0
  ASSERT_EQ(store.save(b.data(), b.size()), StorageStatus::kOk);  // slot 1
  slots.bytes[1][kRecordHeaderBytes + 5] ^= 0x10u;              // one bit of b's payload
  StorageStatus st;
  EXPECT_EQ(load(store, st), a);
  EXPECT_EQ(st, StorageStatus::kOk);
  EXPECT_EQ(store.slot_status(1), StorageStatus::kCorrupt);
  slots.bytes[0][6] ^= 0x01u;  // a's length field
  EXPECT_TRUE(load(store, st).empty());
  EXPECT_EQ(st, StorageStatus::kCorrupt);
}

TEST(RecordStore, AnotherVersionOrAnotherMagicIsForeign) {
  Slots slots;
  {
    RecordStore<Slots> old_layout(slots, kVersion - 1);
    const std::vector<uint8_t> p = pattern(8, 9);
    ASSERT_EQ(old_layout.save(p.data(), p.size()), StorageStatus::kOk);
  }
  RecordStore<Slots> store(slots, kVersion);
  StorageStatus st;
  EXPECT_TRUE(load(store, st).empty());
  EXPECT_EQ(st, StorageStatus::kForeign);
  std::memset(slots.bytes[0], 0x00, sizeof(slots.bytes[0]));  // not erased, not ours
  EXPECT_EQ(store.slot_status(0), StorageStatus::kForeign);
}

TEST(RecordStore, APowerLossAtEveryByteOfASaveLeavesTheOldRecordOrTheNewNeverAHalf) {
  const std::vector<uint8_t> old_rec = pattern(40, 3), new_rec = pattern(40, 4);
  const size_t total = kRecordHeaderBytes + new_rec.size();  // bytes a save programs
  for (size_t k = 0; k <= total; ++k) {
    Slots slots;
    RecordStore<Slots> store(slots, kVersion);
    ASSERT_EQ(store.save(old_rec.data(), old_rec.size()), StorageStatus::kOk);
    slots.fail_after = static_cast<int64_t>(k);
    const StorageStatus saved = store.save(new_rec.data(), new_rec.size());
    slots.fail_after = -1;
    StorageStatus st;
    const std::vector<uint8_t> got = load(store, st);
    ASSERT_EQ(st, StorageStatus::kOk) << k;
    if (k < total) {
      EXPECT_EQ(saved, StorageStatus::kBackendFailed) << k;
      EXPECT_EQ(got, old_rec) << "power lost after " << k << " of " << total << " bytes";
    } else {
      EXPECT_EQ(saved, StorageStatus::kOk);
      EXPECT_EQ(got, new_rec);
    }
  }
  // The first save interrupted: nothing valid, the caller uses defaults.
  for (size_t k = 0; k < total; ++k) {
    Slots slots;
    RecordStore<Slots> store(slots, kVersion);
    slots.fail_after = static_cast<int64_t>(k);
    EXPECT_EQ(store.save(new_rec.data(), new_rec.size()), StorageStatus::kBackendFailed);
    slots.fail_after = -1;
    StorageStatus st;
    EXPECT_TRUE(load(store, st).empty()) << k;
    EXPECT_NE(st, StorageStatus::kOk) << k;
  }
}

TEST(RecordStore, TheSequenceNumberWrapsAndTheNewerRecordStillWins) {
  Slots slots;
  RecordStore<Slots> store(slots, kVersion);
  const std::vector<uint8_t> a = pattern(4, 5), b = pattern(4, 6);
  // Slot 0: a record with sequence 0xFFFFFFFF, as after 2^32 - 1 saves.
  uint8_t h[kRecordHeaderBytes];
  encode_record_header(h, kVersion, 4, 0xFFFFFFFFu, a.data());
  std::memcpy(slots.bytes[0], h, sizeof(h));
  std::memcpy(slots.bytes[0] + kRecordHeaderBytes, a.data(), a.size());
  StorageStatus st;
  ASSERT_EQ(load(store, st), a);
  ASSERT_EQ(store.save(b.data(), b.size()), StorageStatus::kOk);  // slot 1, sequence 0
  EXPECT_EQ(load(store, st), b);
  EXPECT_EQ(slots.bytes[1][8], 0u);  // sequence 0, little-endian
}

TEST(RecordStore, APayloadTooLargeForTheSlotOrTheCallersBufferIsRefused) {
  Slots slots;
  RecordStore<Slots> store(slots, kVersion);
  static_assert(RecordStore<Slots>::kMaxPayload == 64, "slot of 16 + 64 bytes");
  const std::vector<uint8_t> big = pattern(65, 1), ok = pattern(64, 2);
  EXPECT_EQ(store.save(big.data(), big.size()), StorageStatus::kTooLarge);
  EXPECT_EQ(store.slot_status(0), StorageStatus::kEmpty);  // nothing written
  ASSERT_EQ(store.save(ok.data(), ok.size()), StorageStatus::kOk);
  uint8_t small[63];
  size_t len = 1;
  EXPECT_EQ(store.load(small, sizeof(small), len), StorageStatus::kTooLarge);
  EXPECT_EQ(len, 0u);
}

}  // namespace

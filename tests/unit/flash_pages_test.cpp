// The STM32G4 flash-page backend (hal/stm32g4 flash_pages.hpp) under the
// record store, against the model of the flash interface (flash_model.hpp).
#include "ftsmc/hal/stm32g4/flash_pages.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "flash_model.hpp"
#include "ftsmc/hal/storage.hpp"

namespace {

using namespace ftsmc::hal;
using namespace ftsmc::hal::stm32g4;
using Slots = FlashPageSlots<flash_model::Io>;
using Store = RecordStore<Slots>;

constexpr uint16_t kPageA = 254, kPageB = 255;  // the last two pages of bank 2
constexpr uint16_t kVersion = 1;

std::vector<uint8_t> pattern(size_t n, uint8_t seed) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>(seed * 31 + i);
  return v;
}

std::vector<uint8_t> load(flash_model::Model& m, StorageStatus& st) {
  Slots slots(flash_model::Io{&m}, kPageA, kPageB);
  Store store(slots, kVersion);
  uint8_t buf[kRecordMaxPayload];
  size_t len = 0;
  st = store.load(buf, sizeof(buf), len);
  return std::vector<uint8_t>(buf, buf + len);
}

TEST(FlashPages, ARecordSavedInFlashLoadsBackAndTheControllerIsLockedAgain) {
  flash_model::Model m;
  Slots slots(flash_model::Io{&m}, kPageA, kPageB);
  Store store(slots, kVersion);
  const std::vector<uint8_t> p = pattern(37, 1);  // not a multiple of 8: a padded last double word
  ASSERT_EQ(store.save(p.data(), p.size()), StorageStatus::kOk);
  EXPECT_NE(m.regs.CR & flash::kCrLock, 0u);
  EXPECT_EQ(m.regs.CR & (flash::kCrPg | flash::kCrPer), 0u);
  EXPECT_EQ(m.erases, 1u);
  EXPECT_EQ(m.double_words, 2u + 5u);  // header 16 B + payload 37 B in 5 double words
  // The record sits at the start of page 254 (bank 2, 0x0807F000).
  EXPECT_EQ(m.mem[kPageA * flash::kPageBytes + 0], 0x4Du);  // magic, little-endian
  EXPECT_EQ(m.mem[kPageA * flash::kPageBytes + 16], p[0]);
  EXPECT_EQ(m.mem[kPageA * flash::kPageBytes + 16 + 37], 0xFFu);  // padding left erased
  m.reset();  // power cycle
  StorageStatus st;
  EXPECT_EQ(load(m, st), p);
  EXPECT_EQ(st, StorageStatus::kOk);
  const std::vector<uint8_t> q = pattern(8, 2);
  ASSERT_EQ(store.save(q.data(), q.size()), StorageStatus::kOk);  // into page 255
  EXPECT_EQ(load(m, st), q);
  EXPECT_EQ(m.mem[kPageB * flash::kPageBytes + 16], q[0]);
  // The third save reuses page 254: it must erase that page (bank 2) first.
  const std::vector<uint8_t> r = pattern(12, 3);
  ASSERT_EQ(store.save(r.data(), r.size()), StorageStatus::kOk);
  EXPECT_EQ(load(m, st), r);
  EXPECT_EQ(m.erases, 3u);
}

TEST(FlashPages, AWriteProtectedPageFailsTheSaveAndThePreviousRecordStays) {
  flash_model::Model m;
  Slots slots(flash_model::Io{&m}, kPageA, kPageB);
  Store store(slots, kVersion);
  const std::vector<uint8_t> a = pattern(20, 3), b = pattern(20, 4);
  ASSERT_EQ(store.save(a.data(), a.size()), StorageStatus::kOk);
  m.protected_pages.insert(kPageB);
  EXPECT_EQ(store.save(b.data(), b.size()), StorageStatus::kBackendFailed);
  EXPECT_NE(slots.last_errors() & flash::kSrWrperr, 0u);
  StorageStatus st;
  EXPECT_EQ(load(m, st), a);
}

TEST(FlashPages, TheControllerRefusesMisalignedAndRepeatedProgramming) {
  flash_model::Model m;
  Slots slots(flash_model::Io{&m}, kPageA, kPageB);
  const uint8_t d[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  ASSERT_TRUE(slots.erase(0));
  EXPECT_FALSE(slots.program(0, 4, d, 8));  // not on a double word
  EXPECT_NE(slots.last_errors() & flash::kSrPgaerr, 0u);
  ASSERT_TRUE(slots.program(0, 8, d, 8));
  EXPECT_FALSE(slots.program(0, 8, d, 8));  // that double word is no longer erased
  EXPECT_NE(slots.last_errors() & flash::kSrProgerr, 0u);
  uint8_t r[8] = {};
  ASSERT_TRUE(slots.read(0, 8, r, 8));
  for (int i = 0; i < 8; ++i) EXPECT_EQ(r[i], d[i]);
  EXPECT_FALSE(slots.read(0, flash::kPageBytes - 4, r, 8));  // past the page
}

TEST(FlashPages, APowerCutAtEveryStepOfASaveLeavesTheOldRecordNeverAHalf) {
  const std::vector<uint8_t> old_rec = pattern(40, 5), new_rec = pattern(40, 6);
  const int steps = 1 + 2 + 5;  // one erase, 2 header and 5 payload double words
  for (int k = 0; k <= steps; ++k) {
    flash_model::Model m;
    {
      Slots slots(flash_model::Io{&m}, kPageA, kPageB);
      Store store(slots, kVersion);
      ASSERT_EQ(store.save(old_rec.data(), old_rec.size()), StorageStatus::kOk);
      m.double_words_left = k;
      const StorageStatus s = store.save(new_rec.data(), new_rec.size());
      EXPECT_EQ(s == StorageStatus::kOk, k == steps) << k;
    }
    m.double_words_left = -1;
    m.reset();  // power back
    StorageStatus st;
    const std::vector<uint8_t> got = load(m, st);
    ASSERT_EQ(st, StorageStatus::kOk) << k;
    EXPECT_EQ(got, k < steps ? old_rec : new_rec) << "power cut after " << k << " of " << steps << " steps";
  }
}

}  // namespace

// The configuration record (firmware/include/ftsmc/motion/config.hpp): one
// validate(), the fixed-size layout, store / load / restore defaults through
// hal::RecordStore over MemorySlots, corrupted and foreign records.
#include <gtest/gtest.h>

#include <cstring>
#include <limits>

#include "ftsmc/motion/config.hpp"

namespace ftsmc::motion {
namespace {

using Slots = hal::MemorySlots<256>;

Config edited() {
  Config c;
  c.law.v = 19.5f;
  c.law.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
  c.law.beta_p1 = 7;
  c.law.beta_p2 = 5;
  c.law.nominal.m2_kg = 0.55f;
  c.law.delay_periods = 1;
  c.law.period_s = 1e-3f;
  c.limits.joint[1].min_rad = -1.25f;
  c.limits.torque_limit_Nm = 20.0f;
  c.limits.arrival_tolerance_rad = 2e-3f;
  return c;
}

bool same(const Config& a, const Config& b) {
  uint8_t x[kConfigBytes], y[kConfigBytes];
  encode(a, x);
  encode(b, y);
  return std::memcmp(x, y, kConfigBytes) == 0 && law::same_params(a.law, b.law);
}

TEST(MotionConfigTest, ValidateReportsTheLawOrTheLimitsWithTheirOwnStatus) {
  EXPECT_EQ(validate(kDefaultConfig).status, ConfigStatus::kOk);
  Config c;
  c.law.K = -1.0f;
  EXPECT_EQ(validate(c).status, ConfigStatus::kLawInvalid);
  EXPECT_EQ(validate(c).detail, static_cast<uint8_t>(law::ParamStatus::kKNotPositive));
  c = Config{};
  c.limits.duration_min_s = 0.01f;
  EXPECT_EQ(validate(c).status, ConfigStatus::kLimitsInvalid);
  EXPECT_EQ(validate(c).detail, static_cast<uint8_t>(LimitsStatus::kDurationMinTooSmall));
}

// Every field has its own 4 bytes: changing any one field changes exactly
// its bytes (a field left out of visit_fields, or two sharing an offset,
// fails), and decode(encode(c)) is c.
TEST(MotionConfigTest, EachFieldHasItsOwnFourBytesAndTheLayoutRoundTrips) {
  uint8_t base[kConfigBytes];
  encode(kDefaultConfig, base);
  size_t index = 0;
  Config probe;
  visit_fields(probe, [&](auto& field) {
    Config c;
    size_t j = 0;
    visit_fields(c, [&](auto& f) {
      if (j++ == index) f = static_cast<std::remove_reference_t<decltype(f)>>(static_cast<int>(f) + 3);
    });
    uint8_t b[kConfigBytes];
    encode(c, b);
    for (size_t k = 0; k < kConfigBytes; ++k) {
      EXPECT_EQ(b[k] != base[k], b[k] != base[k] && k / 4 == index) << "field " << index << " byte " << k;
    }
    bool changed = false;
    for (size_t k = 4 * index; k < 4 * index + 4; ++k) changed = changed || b[k] != base[k];
    EXPECT_TRUE(changed) << "field " << index;
    Config back;
    ASSERT_TRUE(decode(b, kConfigBytes, back));
    EXPECT_TRUE(same(back, c)) << "field " << index;
    (void)field;
    ++index;
  });
  EXPECT_EQ(index, kConfigFields);
  Config c;
  EXPECT_FALSE(decode(base, kConfigBytes - 1, c));
}

TEST(MotionConfigTest, StoreThenLoadGivesTheStoredConfiguration) {
  Slots slots;
  hal::RecordStore<Slots> st(slots, kConfigVersion);
  Config out;
  EXPECT_EQ(load(st, out).source, ConfigSource::kDefaultsEmpty);
  EXPECT_TRUE(same(out, kDefaultConfig));
  const StoreReport w = store(st, edited());
  EXPECT_TRUE(w.written);
  EXPECT_EQ(w.storage, hal::StorageStatus::kOk);
  const LoadReport r = load(st, out);
  EXPECT_EQ(r.source, ConfigSource::kStored);
  EXPECT_TRUE(same(out, edited()));
  // 0x1011: the defaults are stored, in use from the next load.
  EXPECT_EQ(restore_defaults(st).storage, hal::StorageStatus::kOk);
  EXPECT_EQ(load(st, out).source, ConfigSource::kStored);
  EXPECT_TRUE(same(out, kDefaultConfig));
}

TEST(MotionConfigTest, AnInvalidConfigurationIsNeverStored) {
  Slots slots;
  hal::RecordStore<Slots> st(slots, kConfigVersion);
  ASSERT_TRUE(store(st, edited()).written);
  Config bad = edited();
  bad.limits.torque_limit_Nm = -1.0f;
  const StoreReport w = store(st, bad);
  EXPECT_FALSE(w.written);
  EXPECT_EQ(w.check.status, ConfigStatus::kLimitsInvalid);
  Config out;
  EXPECT_EQ(load(st, out).source, ConfigSource::kStored);
  EXPECT_TRUE(same(out, edited()));
}

TEST(MotionConfigTest, ACorruptedForeignOrInvalidRecordGivesTheDefaultsAndSaysWhy) {
  Config out;
  {  // one flipped payload bit in the only record: CRC
    Slots slots;
    hal::RecordStore<Slots> st(slots, kConfigVersion);
    ASSERT_TRUE(store(st, edited()).written);
    slots.bytes[0][hal::kRecordHeaderBytes + 17] ^= 0x04u;
    const LoadReport r = load(st, out);
    EXPECT_EQ(r.source, ConfigSource::kDefaultsCorrupt);
    EXPECT_EQ(r.storage, hal::StorageStatus::kCorrupt);
    EXPECT_TRUE(same(out, kDefaultConfig));
  }
  {  // another payload version
    Slots slots;
    hal::RecordStore<Slots> other(slots, kConfigVersion + 1);
    uint8_t b[kConfigBytes];
    encode(edited(), b);
    ASSERT_EQ(other.save(b, kConfigBytes), hal::StorageStatus::kOk);
    hal::RecordStore<Slots> st(slots, kConfigVersion);
    EXPECT_EQ(load(st, out).source, ConfigSource::kDefaultsForeign);
    EXPECT_TRUE(same(out, kDefaultConfig));
  }
  {  // a valid record of the wrong length (a shorter layout)
    Slots slots;
    hal::RecordStore<Slots> st(slots, kConfigVersion);
    uint8_t b[kConfigBytes];
    encode(edited(), b);
    ASSERT_EQ(st.save(b, kConfigBytes - 4), hal::StorageStatus::kOk);
    EXPECT_EQ(load(st, out).source, ConfigSource::kDefaultsCorrupt);
    EXPECT_TRUE(same(out, kDefaultConfig));
  }
  {  // a valid record whose content fails validate()
    Slots slots;
    hal::RecordStore<Slots> st(slots, kConfigVersion);
    Config bad = edited();
    bad.law.n = 1.5f;
    uint8_t b[kConfigBytes];
    encode(bad, b);
    ASSERT_EQ(st.save(b, kConfigBytes), hal::StorageStatus::kOk);
    const LoadReport r = load(st, out);
    EXPECT_EQ(r.source, ConfigSource::kDefaultsInvalid);
    EXPECT_EQ(r.check.status, ConfigStatus::kLawInvalid);
    EXPECT_EQ(r.check.detail, static_cast<uint8_t>(law::ParamStatus::kNNotAboveTwo));
    EXPECT_TRUE(same(out, kDefaultConfig));
  }
  {  // a corrupted newer record falls back to the older valid one
    Slots slots;
    hal::RecordStore<Slots> st(slots, kConfigVersion);
    ASSERT_TRUE(store(st, edited()).written);
    ASSERT_TRUE(store(st, kDefaultConfig).written);  // slot 1, newer
    slots.bytes[1][hal::kRecordHeaderBytes + 3] ^= 0x80u;
    EXPECT_EQ(load(st, out).source, ConfigSource::kStored);
    EXPECT_TRUE(same(out, edited()));
  }
}

}  // namespace
}  // namespace ftsmc::motion

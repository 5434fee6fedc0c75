// The controller's configuration: the law's parameters (with the nominal
// arm, law::Params::nominal) and the motion limits, with one validate() and
// a versioned, fixed-size record for hal::RecordStore (store, restore
// defaults, load at boot).
//
// Payload (kConfigVersion 1, kConfigBytes, little-endian): the fields in the
// order of visit_fields() below, each 4 bytes (float bits, int32, or the
// NtsmcLayer as u32). encode() and decode() both walk visit_fields(): the
// layout exists once.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ftsmc/hal/storage.hpp"
#include "ftsmc/law.hpp"
#include "ftsmc/motion/limits.hpp"

namespace ftsmc::motion {

struct Config {
  law::Params law = law::kPaperParams;
  Limits limits = kDefaultLimits;
};

constexpr Config kDefaultConfig{};

// Why a Config is rejected. Numbered, never renumbered.
enum class ConfigStatus : uint8_t {
  kOk = 0,
  kLawInvalid = 1,     // detail: law::ParamStatus
  kLimitsInvalid = 2,  // detail: LimitsStatus
};

struct ConfigCheck {
  ConfigStatus status = ConfigStatus::kOk;
  uint8_t detail = 0;
};

constexpr ConfigCheck validate(const Config& c) {
  const law::ParamStatus ps = law::validate(c.law);
  if (ps != law::ParamStatus::kOk) return {ConfigStatus::kLawInvalid, static_cast<uint8_t>(ps)};
  const LimitsStatus ls = validate(c.limits);
  if (ls != LimitsStatus::kOk) return {ConfigStatus::kLimitsInvalid, static_cast<uint8_t>(ls)};
  return {};
}
static_assert(validate(kDefaultConfig).status == ConfigStatus::kOk, "the default configuration is valid");

// Calls f(float&), f(int32_t&) or f(law::NtsmcLayer&) for every field, in
// the record's order. Append new fields at the end and bump kConfigVersion.
template <class C, class F>
constexpr void visit_fields(C& c, F&& f) {
  auto& l = c.law;
  f(l.n); f(l.T_s); f(l.tf_s); f(l.beta_p1); f(l.beta_p2); f(l.K); f(l.eps); f(l.v);
  f(l.ntsmc_layer); f(l.layer_dt_s); f(l.ntsmc_eps); f(l.delay_periods); f(l.period_s);
  f(l.nominal.m1_kg); f(l.nominal.m2_kg); f(l.nominal.l1_m); f(l.nominal.l2_m); f(l.nominal.g_mps2);
  f(l.tau_min_s); f(l.max_abs_error_rad); f(l.max_abs_velocity_radps);
  auto& m = c.limits;
  f(m.joint[0].min_rad); f(m.joint[0].max_rad); f(m.joint[1].min_rad); f(m.joint[1].max_rad);
  f(m.duration_min_s); f(m.duration_max_s); f(m.torque_limit_Nm); f(m.arrival_tolerance_rad);
}

constexpr uint16_t kConfigVersion = 1;
constexpr size_t kConfigFields = 29;
constexpr size_t kConfigBytes = 4 * kConfigFields;

void encode(const Config& c, uint8_t (&out)[kConfigBytes]);
// false (and `c` untouched) unless len == kConfigBytes; the values are not
// validated here (load() does it).
bool decode(const uint8_t* in, size_t len, Config& c);

// Where the configuration in use came from. Numbered, never renumbered.
enum class ConfigSource : uint8_t {
  kStored = 0,            // the stored record, valid
  kDefaultsEmpty = 1,     // no record: the defaults
  kDefaultsCorrupt = 2,   // a record of ours with a bad CRC or length: the defaults
  kDefaultsForeign = 3,   // another magic or another version: the defaults
  kDefaultsInvalid = 4,   // a record whose content fails validate(): the defaults
  kDefaultsBackendFailed = 5,  // storage unreadable: the defaults
  kDefaultsOtherPeriod = 6,    // valid, but its delay compensation is for another rate (the task checks): the defaults
};

struct LoadReport {
  ConfigSource source = ConfigSource::kDefaultsEmpty;
  hal::StorageStatus storage = hal::StorageStatus::kEmpty;
  ConfigCheck check;  // kDefaultsInvalid: why the stored content was rejected
};

// At boot: the stored configuration if valid, else `defaults`, and why.
template <class Slots>
LoadReport load(hal::RecordStore<Slots>& store, Config& out, const Config& defaults = kDefaultConfig) {
  LoadReport r;
  uint8_t buf[kConfigBytes] = {};
  size_t len = 0;
  r.storage = store.load(buf, sizeof buf, len);
  out = defaults;
  switch (r.storage) {
    case hal::StorageStatus::kOk: break;
    case hal::StorageStatus::kEmpty: r.source = ConfigSource::kDefaultsEmpty; return r;
    case hal::StorageStatus::kForeign: r.source = ConfigSource::kDefaultsForeign; return r;
    case hal::StorageStatus::kBackendFailed: r.source = ConfigSource::kDefaultsBackendFailed; return r;
    default: r.source = ConfigSource::kDefaultsCorrupt; return r;  // kCorrupt, kTooLarge
  }
  Config c;
  if (!decode(buf, len, c)) {
    r.source = ConfigSource::kDefaultsCorrupt;
    return r;
  }
  r.check = validate(c);
  if (r.check.status != ConfigStatus::kOk) {
    r.source = ConfigSource::kDefaultsInvalid;
    return r;
  }
  out = c;
  r.source = ConfigSource::kStored;
  return r;
}

struct StoreReport {
  ConfigCheck check;  // not kOk: nothing was written
  bool written = false;
  hal::StorageStatus storage = hal::StorageStatus::kOk;  // of the save, when written
};

// 0x1010 store: saves a valid configuration; an invalid one is never
// written (storage untouched).
template <class Slots>
StoreReport store(hal::RecordStore<Slots>& st, const Config& c) {
  StoreReport r;
  r.check = validate(c);
  if (r.check.status != ConfigStatus::kOk) return r;
  uint8_t buf[kConfigBytes] = {};
  encode(c, buf);
  r.written = true;
  r.storage = st.save(buf, sizeof buf);
  return r;
}

// 0x1011 restore defaults: the defaults become the stored record, in use
// from the next load() (CiA 301: after the next reset).
template <class Slots>
StoreReport restore_defaults(hal::RecordStore<Slots>& st, const Config& defaults = kDefaultConfig) {
  return store(st, defaults);
}

}  // namespace ftsmc::motion

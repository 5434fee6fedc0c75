// The accessors of the controller's motion objects (docs/motion.md,
// "Proposed CANopen objects"; rows in task/controller_od.hpp): 0x2000 the
// motion command, 0x2001 the motion status, 0x2002 the last waypoint
// received by RPDO, 0x2003 the waypoint queue, 0x2100 / 0x2101 the
// configuration record's fields 0..20 (law) and 21..28 (limits), sub-index
// = field + 1. REAL32 values travel as their IEEE 754 bits.
//
// A configuration write is allowed only in service mode and while
// motion::may_configure() allows it; the field is written in place and the
// whole law (or the whole Limits) checked by the same validate() the
// motion core uses; a refused value is put back and answered with the
// abort code of its status (task/motion_aborts.hpp).
//
// 0x1010:1 / 0x1011:1 (CiA 301): a write of the signature "save" stores the
// configuration in use (not while moving), of "load" stores the defaults,
// in use from the next start (the defaults: ControlConfig's law and limits
// as given to the task); a read gives 1 (the device saves on
// command). 0x2102: where the configuration in use came from at start.
#pragma once

#include <cstdint>
#include <type_traits>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/motion/config.hpp"
#include "ftsmc/task/motion_aborts.hpp"
#include "ftsmc/task/service.hpp"
#include "ftsmc/task/types.hpp"

namespace ftsmc::task::od {

constexpr uint32_t bits_of(float f) { return __builtin_bit_cast(uint32_t, f); }
constexpr float float_of(uint32_t b) { return __builtin_bit_cast(float, b); }

// The fields 0..20 of the configuration record live in ControlConfig::law,
// 21..28 in ControlConfig::motion_limits.
constexpr int kLawFields = 21;

template <class L, class M>
struct ConfigView {
  L& law;
  M& limits;
};

struct MotionObjects {
  using Ctx = ServiceObjects;

  // ---- 0x2100 / 0x2101: configuration fields
  // One accessor per field for the table, one function for the work: the
  // field is a run-time argument of read_field() / write_field(), so the
  // walk over the fields is compiled once, not once per field.
  template <int kField>
  static constexpr uint32_t config_read(const Ctx& o, const ControlConfig& c) {
    return read_field(kField, o, c);
  }
  template <int kField>
  static uint32_t config_write(Ctx& o, ControlConfig& c, uint32_t raw) {
    return write_field(kField, o, c, raw);
  }

  __attribute__((noinline)) static constexpr uint32_t read_field(int field, const Ctx&, const ControlConfig& c) {
    ConfigView<const law::Params, const motion::Limits> v{c.law, c.motion_limits};
    uint32_t out = 0;
    int n = 0;
    motion::visit_fields(v, [&](const auto& x) {
      if (n++ != field) return;
      using T = std::decay_t<decltype(x)>;
      if constexpr (std::is_same_v<T, float>) {
        out = bits_of(x);
      } else {
        out = static_cast<uint32_t>(x);
      }
    });
    return out;
  }

  __attribute__((noinline)) static uint32_t write_field(int field, Ctx& o, ControlConfig& c, uint32_t raw) {
    if (o.service == nullptr || !c.service) return canopen::kSdoAbortState;
    Service& s = *o.service;
    const motion::CommandRefusal busy = motion::may_configure(s.state);
    if (busy != motion::CommandRefusal::kNone) {
      s.note_refusal(busy, motion::MoveRefusal::kNone, 0);
      return command_abort(busy, motion::MoveRefusal::kNone, 0);
    }
    ConfigView<law::Params, motion::Limits> v{c.law, c.motion_limits};
    uint32_t old = 0;
    float written = 0.0f;
    int n = 0;
    const auto put = [&](auto& x, uint32_t bits, bool keep_old) {
      using T = std::decay_t<decltype(x)>;
      if constexpr (std::is_same_v<T, float>) {
        if (keep_old) old = bits_of(x);
        x = float_of(bits);
        written = x;
      } else if constexpr (std::is_same_v<T, int32_t>) {
        if (keep_old) old = static_cast<uint32_t>(x);
        x = static_cast<int32_t>(bits);
        written = static_cast<float>(x);
      } else {
        if (keep_old) old = static_cast<uint32_t>(x);
        x = static_cast<T>(bits);
      }
    };
    motion::visit_fields(v, [&](auto& x) {
      if (n++ == field) put(x, raw, true);
    });
    uint8_t status = 0;
    RefusalKind kind = RefusalKind::kParam;
    float side_value = written;
    if (field < kLawFields) {
      status = static_cast<uint8_t>(law::validate(c.law));
      if (status == 0 && !period_fits(c.law, c.rate_hz)) {
        // The period's range is then the task's period alone: above or
        // below it (0x2100:13 or a delay switched on over a stale period).
        status = static_cast<uint8_t>(law::ParamStatus::kPeriodInvalid);
        side_value = c.law.period_s - task_period_s(c.rate_hz);
      }
    } else {
      kind = RefusalKind::kLimits;
      status = static_cast<uint8_t>(motion::validate(c.motion_limits));
    }
    if (status != 0) {
      n = 0;
      const float w = side_value;
      motion::visit_fields(v, [&](auto& x) {
        if (n++ == field) put(x, old, false);
      });
      return refusal_abort(kind, status, side_of(w));
    }
    s.params.law = c.law;
    s.params.limits = c.motion_limits;
    motion::configuration_changed(s.state);
    return 0;
  }

  // ---- 0x1010 / 0x1011: store, restore defaults; 0x2102: the source at start
  static constexpr uint32_t kSignatureSave = 0x65766173;  // "save", little-endian
  static constexpr uint32_t kSignatureLoad = 0x64616F6C;  // "load"
  static constexpr uint32_t saves_on_command(const Ctx&, const ControlConfig&) { return 1u; }
  static uint32_t store_abort(const motion::StoreReport& r) {
    if (r.check.status != motion::ConfigStatus::kOk) return kStoreAbortSignature;  // never written
    return r.storage == hal::StorageStatus::kOk ? 0u : kStoreAbortBackend;
  }
  static uint32_t write_store(Ctx& o, ControlConfig& c, uint32_t raw) {
    if (raw != kSignatureSave) return kStoreAbortSignature;
    if (o.service == nullptr) return kStoreAbortBackend;
    const Service& s = *o.service;
    if (motion::may_configure(s.state) != motion::CommandRefusal::kNone) return kStoreAbortMoving;
    if (s.storage == nullptr) return kStoreAbortBackend;
    return store_abort(s.storage->save(s.storage->store, motion::Config{c.law, c.motion_limits}));
  }
  static uint32_t write_restore(Ctx& o, ControlConfig&, uint32_t raw) {
    if (raw != kSignatureLoad) return kStoreAbortSignature;
    if (o.service == nullptr || o.service->storage == nullptr) return kStoreAbortBackend;
    const ConfigStorage& st = *o.service->storage;
    return store_abort(st.restore_defaults(st.store, o.service->defaults));
  }
  static constexpr uint32_t config_source(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? static_cast<uint32_t>(motion::ConfigSource::kDefaultsBackendFailed)
                                : static_cast<uint32_t>(o.service->boot.source);
  }
  // The ConfigCheck in one UNSIGNED8: status << 5 | detail (kDefaultsInvalid:
  // why the stored record was rejected; otherwise 0). Every ParamStatus and
  // LimitsStatus is below 32.
  static constexpr uint32_t config_detail(const Ctx& o, const ControlConfig&) {
    if (o.service == nullptr) return 0u;
    const motion::ConfigCheck& k = o.service->boot.check;
    return ((static_cast<uint32_t>(k.status) << 5) | (k.detail & 0x1Fu)) & 0xFFu;
  }
  static_assert(static_cast<uint32_t>(law::ParamStatus::kDisturbanceGainInvalid) < 32u &&
                    static_cast<uint32_t>(motion::LimitsStatus::kToleranceNotPositive) < 32u,
                "0x2102:2 packs a ParamStatus or LimitsStatus into 5 bits");

  // ---- 0x2000: the command
  static constexpr uint32_t controlword(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : o.service->controlword;
  }
  static uint32_t write_controlword(Ctx& o, ControlConfig&, uint32_t raw) {
    if (o.service == nullptr) return canopen::kSdoAbortState;
    Service& s = *o.service;
    s.controlword = static_cast<uint16_t>(raw);
    motion::CommandRefusal r = motion::CommandRefusal::kNone;
    if (s.controlword >= motion::kCommandCount) {
      r = motion::CommandRefusal::kUnknownCommand;
    } else if (!s.stepping) {
      r = motion::CommandRefusal::kNotAllowedInState;  // the supervisor has not started (or has ended)
    }
    if (r != motion::CommandRefusal::kNone) {
      s.note_refusal(r, motion::MoveRefusal::kNone, 0);
      return command_abort(r, motion::MoveRefusal::kNone, 0);
    }
    s.command = motion::CommandFrame{s.controlword, s.q_target_rad, s.D_s};
    s.has_command = true;
    s.answer_queued = true;
    s.answer_checking = false;
    return kSdoAnswerDeferred;
  }
  template <int kArg>  // 0, 1: q*; 2: D
  static constexpr uint32_t argument(const Ctx& o, const ControlConfig&) {
    if (o.service == nullptr) return 0u;
    return bits_of(kArg < 2 ? o.service->q_target_rad[kArg < 2 ? kArg : 0] : o.service->D_s);
  }
  template <int kArg>
  static uint32_t write_argument(Ctx& o, ControlConfig&, uint32_t raw) {
    if (o.service == nullptr) return canopen::kSdoAbortState;
    const float x = float_of(raw);
    if (!is_finite(x)) {
      o.service->note_refusal(motion::CommandRefusal::kNonFiniteValue, motion::MoveRefusal::kNone, 0);
      return command_abort(motion::CommandRefusal::kNonFiniteValue, motion::MoveRefusal::kNone, 0);
    }
    if (kArg < 2) {
      o.service->q_target_rad[kArg < 2 ? kArg : 0] = x;
    } else {
      o.service->D_s = x;
    }
    return 0;
  }

  // ---- 0x2001: the status (the last cycle's supervisor output)
  static constexpr uint32_t state(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : static_cast<uint32_t>(o.service->out.state);
  }
  static constexpr uint32_t last_refusal(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : static_cast<uint32_t>(o.service->last_refusal);
  }
  static constexpr uint32_t last_move_refusal(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : static_cast<uint32_t>(o.service->last_move_refusal);
  }
  static constexpr uint32_t last_move_detail(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : o.service->last_move_detail;
  }
  static constexpr uint32_t time_to_tf(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : bits_of(o.service->out.time_to_tf_s);
  }
  template <int kJoint>
  static constexpr uint32_t e_at_tf(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : bits_of(o.service->out.e_at_tf_rad[kJoint]);
  }
  static constexpr uint32_t fault_code(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : o.service->out.fault_code;
  }
  static constexpr uint32_t fault_node(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : static_cast<uint32_t>(o.service->out.fault_node);
  }
  static constexpr uint32_t check_pending(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : (o.service->out.check_pending ? 1u : 0u);
  }

  // ---- 0x2002: the last waypoint received by RPDO; 0x2003: the queue
  static constexpr uint32_t waypoint_t(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : o.service->last_waypoint.t_us;
  }
  template <int kJoint>
  static constexpr uint32_t waypoint_q(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : static_cast<uint32_t>(o.service->last_waypoint.q_raw[kJoint]) & 0xFFFFu;
  }
  static constexpr uint32_t waypoints_queued(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : static_cast<uint32_t>(o.service->waypoints_queued());
  }
  static constexpr uint32_t waypoint_overflows(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : o.service->waypoint_overflows();
  }
  static constexpr uint32_t waypoint_underflows(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : o.service->state.reference.waypoints.underflow_count();
  }
  static constexpr uint32_t waypoint_underflow_now(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : (o.service->out.waypoint_underflow ? 1u : 0u);
  }
  static constexpr uint32_t last_waypoint_refusal(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : static_cast<uint32_t>(o.service->last_waypoint_refusal);
  }
  static constexpr uint32_t waypoints_refused(const Ctx& o, const ControlConfig&) {
    return o.service == nullptr ? 0u : o.service->waypoints_refused;
  }
};

}  // namespace ftsmc::task::od

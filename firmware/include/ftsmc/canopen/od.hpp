// A CANopen object dictionary as one constexpr table per device, after
// CANopenNode's OD.c: every entry carries its metadata (index, sub-index,
// data type, access, default, range, name, unit) AND where its live value
// lives: a member pointer into the device's state struct, or read/write
// accessor functions for computed objects and objects with side effects.
// read()/write() and the expedited SDO upload()/download() are generic code
// over such a table: no switch on raw indices. Firmware rules: no heap, no
// exceptions, no floating point.
//
// Entry<State, Ctx>: State is the struct the member pointers point into;
// Ctx is what accessors get besides it (NoContext when State is enough).
#pragma once

#include <cstddef>
#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/od_types.hpp"

namespace ftsmc::canopen::od {

// The EDS text of an entry (its names and unit): the host's tools (the EDS
// generator, the docs, the tests) read it; the firmware never does. With
// FTSMC_OD_NAMES=0 (the Cortex-M builds, toolchain/cpu/common.cmake) the
// rows keep their text in the source and the image holds none of it: the
// same table, its strings compiled to nothing.
#ifndef FTSMC_OD_NAMES
#define FTSMC_OD_NAMES 1
#endif
#if FTSMC_OD_NAMES
using Text = const char*;
#else
struct Text {
  constexpr Text() = default;
  constexpr Text(const char*) {}  // NOLINT: implicit, as the rows' literals are
};
#endif

template <class State, class Ctx = NoContext>
struct Entry {
  using StateType = State;
  using CtxType = Ctx;
  using StorageType = Storage<State, Ctx>;
  uint16_t index;
  uint8_t sub;
  ObjectCode object;       // of the whole index (same on every sub-index row)
  DataType type;
  Access access;
  bool pdo_mappable;
  uint32_t default_value;  // power-on value (raw bits); + node id when node_relative
  bool node_relative;      // EDS "$NODEID+..."
  Text object_name;        // the index's name (EDS ParameterName of [XXXX])
  Text name;               // the sub-index's name (same as object_name for a VAR)
  Text unit = "";          // of the value on the wire, "" when it has none
  Storage<State, Ctx> at = {};
  Range range = {};

  constexpr int64_t lowest() const { return range.limited ? range.lo : type_min(type); }
  constexpr int64_t highest() const { return range.limited ? range.hi : type_max(type); }
};

constexpr uint32_t default_for(uint32_t default_value, bool node_relative, uint8_t node) {
  return node_relative ? default_value + node : default_value;
}
template <class E>
constexpr uint32_t default_for(const E& e, uint8_t node) {
  return default_for(e.default_value, e.node_relative, node);
}

// PDO mapping entries: index << 16 | sub << 8 | bit length.
constexpr uint32_t map(uint16_t index, uint8_t sub, uint8_t bits) {
  return (uint32_t{index} << 16) | (uint32_t{sub} << 8) | bits;
}

// A view of one device's table, ordered by (index, sub).
template <class E>
struct Table {
  const E* rows;
  size_t size;

  constexpr const E* begin() const { return rows; }
  constexpr const E* end() const { return rows + size; }
  // nullptr when (index, sub) is not in the dictionary. A binary search
  // over the (index, sub) order (well_formed() checks it): an SDO request
  // costs a few comparisons, not a walk over the table, on the cycle's
  // budget.
  constexpr const E* find(uint16_t index, uint8_t sub) const {
    const uint32_t key = (uint32_t{index} << 8) | sub;
    size_t lo = 0, hi = size;  // the entry, if any, is in [lo, hi)
    while (lo < hi) {
      const size_t mid = lo + (hi - lo) / 2;
      const uint32_t k = (uint32_t{rows[mid].index} << 8) | rows[mid].sub;
      if (k == key) return &rows[mid];
      if (k < key) {
        lo = mid + 1;
      } else {
        hi = mid;
      }
    }
    return nullptr;
  }
  constexpr bool has_index(uint16_t index) const {
    for (const E& e : *this) {
      if (e.index == index) return true;
    }
    return false;
  }
  // The default of an entry that must exist (a compile error in a constant
  // expression when it does not).
  constexpr uint32_t default_of(uint16_t index, uint8_t sub) const {
    const E* e = find(index, sub);
    return e != nullptr ? e->default_value : missing_entry();
  }

  // Ordered by (index, sub); a VAR has only sub 0; the sub 0 of an
  // ARRAY/RECORD holds its highest sub-index; every type has a size; a
  // range lies inside the type and inside what the member holds; a
  // writable entry stores (or its range admits its default only).
  constexpr bool well_formed() const {
    for (size_t k = 0; k < size; ++k) {
      const E& e = rows[k];
      if (size_of(e.type) == 0) return false;
      if (e.object == ObjectCode::kVar && e.sub != 0) return false;
      if (k > 0) {
        const E& p = rows[k - 1];
        if (p.index > e.index || (p.index == e.index && p.sub >= e.sub)) return false;
        if (p.index == e.index && p.object != e.object) return false;
      }
      if (e.object != ObjectCode::kVar && e.sub == 0) {
        uint32_t highest = 0;
        for (const E& s : *this) {
          if (s.index == e.index && s.sub > highest) highest = s.sub;
        }
        if (e.default_value != highest) return false;
      }
      if (e.lowest() > e.highest() || e.lowest() < type_min(e.type) || e.highest() > type_max(e.type)) {
        return false;
      }
      if (e.at.kind != decltype(e.at)::Kind::kNone && !e.at.has_write && writable(e.access) &&
          (e.lowest() < e.at.holds_min() || e.highest() > e.at.holds_max())) {
        return false;
      }
      if (writable(e.access) && !e.at.stores() &&
          !(e.range.limited && e.range.lo == e.range.hi &&
            e.range.lo == value_of(e.type, e.default_value) && !e.node_relative)) {
        return false;
      }
    }
    return true;
  }

 private:
  static uint32_t missing_entry() { return 0; }  // not constexpr: a constant lookup of a missing entry does not compile
};

template <class E, size_t N>
constexpr Table<E> table(const E (&rows)[N]) {
  return Table<E>{rows, N};
}

// The entry's present value, raw bits of its type.
template <class E>
constexpr uint32_t read(const E& e, const typename E::CtxType& c, const typename E::StateType& s,
                        uint8_t node) {
  uint32_t v = default_for(e, node);
  if (e.at.has_read) v = e.at.read(c, s);
  else if (e.at.kind != decltype(e.at)::Kind::kNone) v = e.at.load(s);
  return v & mask_of(e.type);
}

// Writes raw bits of the entry's type: checks the range, then stores or
// calls the write accessor. Returns 0 or the SDO abort code (range:
// 0x06090030). Access and size are the caller's (download()).
template <class E>
constexpr uint32_t write(const E& e, typename E::CtxType& c, typename E::StateType& s, uint32_t raw) {
  const uint32_t bits = raw & mask_of(e.type);
  const int64_t v = value_of(e.type, bits);
  if (v < e.lowest() || v > e.highest()) return kSdoAbortRange;
  if (e.at.has_write) return e.at.write(c, s, bits);
  e.at.store(s, v);
  return 0;
}

// Expedited SDO over a table, in CiA 301's order of checks: existence
// (0x06020000 no object / 0x06090011 no sub-index), access (0x06010001
// write only / 0x06010002 read only), size (0x06070010), range, value.
struct UploadResult {
  uint32_t abort = 0;  // 0: value/size valid
  uint32_t value = 0;
  uint8_t size = 0;
};

template <class E>
constexpr uint32_t lookup_abort(const Table<E>& t, uint16_t index, const E* e) {
  return e != nullptr ? 0 : (t.has_index(index) ? kSdoAbortNoSubindex : kSdoAbortNoObject);
}

template <class E>
constexpr UploadResult upload(const Table<E>& t, const typename E::CtxType& c,
                              const typename E::StateType& s, uint8_t node, uint16_t index, uint8_t sub) {
  const E* e = t.find(index, sub);
  UploadResult r;
  r.abort = lookup_abort(t, index, e);
  if (r.abort != 0) return r;
  if (!readable(e->access)) {
    r.abort = kSdoAbortWriteOnly;
    return r;
  }
  r.value = read(*e, c, s, node);
  r.size = size_of(e->type);
  return r;
}

// size: the byte count the request carries.
template <class E>
constexpr uint32_t download(const Table<E>& t, typename E::CtxType& c, typename E::StateType& s,
                            uint16_t index, uint8_t sub, uint32_t value, uint8_t size) {
  const E* e = t.find(index, sub);
  const uint32_t abort = lookup_abort(t, index, e);
  if (abort != 0) return abort;
  if (!writable(e->access)) return kSdoAbortReadOnly;
  if (size != size_of(e->type)) return kSdoAbortLength;
  return write(*e, c, s, value);
}

// A table that owns its rows: what with_defaults() returns.
template <class E, size_t N>
struct Rows {
  E row[N];
  constexpr Table<E> table() const { return Table<E>{row, N}; }
};

// The rows with every default of an entry whose value lives in State read
// from `defaults` (the device's default state), so that the struct's
// initialisers are the one statement of those values.
template <class E, size_t N>
constexpr Rows<E, N> with_defaults(const E (&rows)[N], const typename E::CtxType& c,
                                   const typename E::StateType& defaults) {
  Rows<E, N> out{};
  for (size_t k = 0; k < N; ++k) {
    out.row[k] = rows[k];
    if (rows[k].at.has_value()) out.row[k].default_value = read(rows[k], c, defaults, 0);
  }
  return out;
}

}  // namespace ftsmc::canopen::od

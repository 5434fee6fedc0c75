// The vocabulary of an object dictionary entry (canopen/od.hpp): CiA 301
// data types, object codes, access, write ranges, and Storage, where an
// entry's live value lives (a member pointer into the device's state, or
// read/write accessors). Firmware rules: no heap, no exceptions, no
// floating point.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ftsmc::canopen::od {

// CiA 301 data type indices (table 44) used here.
enum class DataType : uint16_t {
  kBoolean = 0x0001,
  kInteger8 = 0x0002,
  kInteger16 = 0x0003,
  kInteger32 = 0x0004,
  kUnsigned8 = 0x0005,
  kUnsigned16 = 0x0006,
  kUnsigned32 = 0x0007,
  // IEEE 754 single: the table carries its raw bits (no floating point
  // here); the entry's write accessor checks the value.
  kReal32 = 0x0008,
};

constexpr uint8_t size_of(DataType t) {
  switch (t) {
    case DataType::kBoolean: case DataType::kInteger8: case DataType::kUnsigned8: return 1;
    case DataType::kInteger16: case DataType::kUnsigned16: return 2;
    case DataType::kInteger32: case DataType::kUnsigned32: case DataType::kReal32: return 4;
  }
  return 0;
}
constexpr bool is_signed(DataType t) {
  return t == DataType::kInteger8 || t == DataType::kInteger16 || t == DataType::kInteger32;
}
// The raw bits of a value of type t (upload, download and EDS all carry these).
constexpr uint32_t mask_of(DataType t) {
  return size_of(t) >= 4 ? 0xFFFFFFFFu : (uint32_t{1} << (8u * size_of(t))) - 1u;
}
// raw bits -> value in the type's domain (sign-extended for the signed types).
constexpr int64_t value_of(DataType t, uint32_t raw) {
  const uint32_t bits = raw & mask_of(t);
  if (!is_signed(t)) return int64_t{bits};
  const uint32_t sign = uint32_t{1} << (8u * size_of(t) - 1u);
  return (bits & sign) != 0 ? int64_t{bits} - 2 * int64_t{sign} : int64_t{bits};
}
constexpr int64_t type_min(DataType t) { return is_signed(t) ? value_of(t, mask_of(t) / 2u + 1u) : 0; }
constexpr int64_t type_max(DataType t) { return is_signed(t) ? int64_t{mask_of(t) / 2u} : int64_t{mask_of(t)}; }

// CiA 301 object codes (table 42).
enum class ObjectCode : uint8_t { kVar = 0x7, kArray = 0x8, kRecord = 0x9 };

// EDS AccessType. kRo: read only, may change (process data); kConst: never
// changes; kRw / kWo as in CiA 306.
enum class Access : uint8_t { kRo, kConst, kRw, kWo };
constexpr bool readable(Access a) { return a != Access::kWo; }
constexpr bool writable(Access a) { return a == Access::kRw || a == Access::kWo; }

// The values a write may carry, in the type's domain (value_of); unlimited:
// the whole type.
struct Range {
  bool limited = false;
  int64_t lo = 0;
  int64_t hi = 0;
};
constexpr Range range(int64_t lo, int64_t hi) { return Range{true, lo, hi}; }
constexpr Range only(int64_t v) { return Range{true, v, v}; }

// An empty accessor context.
struct NoContext {};

// Where an entry's value lives. Read: the read accessor if set, else the
// member; none of both: the entry's default (a constant). Write: the write
// accessor if set (it stores and acts, and returns 0 or an SDO abort code),
// else the member.
template <class State, class Ctx = NoContext>
struct Storage {
  using ReadFn = uint32_t (*)(const Ctx&, const State&);
  using WriteFn = uint32_t (*)(Ctx&, State&, uint32_t raw);
  enum class Kind : uint8_t { kNone, kU8, kU16, kU32, kI8, kI16, kI32 };
  union Field {
    struct Empty {} none;
    uint8_t State::*u8;
    uint16_t State::*u16;
    uint32_t State::*u32;
    int8_t State::*i8;
    int16_t State::*i16;
    int32_t State::*i32;
    constexpr Field() : none{} {}
    constexpr Field(uint8_t State::*p) : u8(p) {}
    constexpr Field(uint16_t State::*p) : u16(p) {}
    constexpr Field(uint32_t State::*p) : u32(p) {}
    constexpr Field(int8_t State::*p) : i8(p) {}
    constexpr Field(int16_t State::*p) : i16(p) {}
    constexpr Field(int32_t State::*p) : i32(p) {}
  };

  Kind kind = Kind::kNone;
  Field field{};
  ReadFn read = nullptr;
  WriteFn write = nullptr;
  bool has_read = false;
  bool has_write = false;

  // Whether read / write are set is kept in has_read / has_write, set by the
  // constructor that takes them: the table is checked at compile time, and
  // GCC's UBSan instrumentation makes a function pointer compared with
  // nullptr not a constant expression. A null accessor does not compile
  // (the nullptr_t overloads are deleted).
  constexpr Storage() = default;
  constexpr Storage(uint8_t State::*p) : kind(Kind::kU8), field(p) {}
  constexpr Storage(uint16_t State::*p) : kind(Kind::kU16), field(p) {}
  constexpr Storage(uint32_t State::*p) : kind(Kind::kU32), field(p) {}
  constexpr Storage(int8_t State::*p) : kind(Kind::kI8), field(p) {}
  constexpr Storage(int16_t State::*p) : kind(Kind::kI16), field(p) {}
  constexpr Storage(int32_t State::*p) : kind(Kind::kI32), field(p) {}
  constexpr Storage(uint8_t State::*p, WriteFn w) : kind(Kind::kU8), field(p), write(w), has_write(true) {}
  constexpr Storage(uint16_t State::*p, WriteFn w) : kind(Kind::kU16), field(p), write(w), has_write(true) {}
  constexpr Storage(uint32_t State::*p, WriteFn w) : kind(Kind::kU32), field(p), write(w), has_write(true) {}
  constexpr Storage(int8_t State::*p, WriteFn w) : kind(Kind::kI8), field(p), write(w), has_write(true) {}
  constexpr Storage(int16_t State::*p, WriteFn w) : kind(Kind::kI16), field(p), write(w), has_write(true) {}
  constexpr Storage(int32_t State::*p, WriteFn w) : kind(Kind::kI32), field(p), write(w), has_write(true) {}
  constexpr Storage(ReadFn r) : read(r), has_read(true) {}
  constexpr Storage(ReadFn r, WriteFn w) : read(r), write(w), has_read(true), has_write(true) {}
  template <class P>
  Storage(P, std::nullptr_t) = delete;
  Storage(std::nullptr_t) = delete;
  Storage(std::nullptr_t, WriteFn) = delete;

  constexpr bool has_value() const { return has_read || kind != Kind::kNone; }
  constexpr bool stores() const { return has_write || kind != Kind::kNone; }

  // The member's value as raw bits (two's complement for the signed kinds).
  constexpr uint32_t load(const State& s) const {
    switch (kind) {
      case Kind::kNone: break;
      case Kind::kU8: return s.*(field.u8);
      case Kind::kU16: return s.*(field.u16);
      case Kind::kU32: return s.*(field.u32);
      case Kind::kI8: return static_cast<uint32_t>(static_cast<int32_t>(s.*(field.i8)));
      case Kind::kI16: return static_cast<uint32_t>(static_cast<int32_t>(s.*(field.i16)));
      case Kind::kI32: return static_cast<uint32_t>(s.*(field.i32));
    }
    return 0;
  }
  // Stores a value already checked against the entry's type and range.
  constexpr void store(State& s, int64_t v) const {
    switch (kind) {
      case Kind::kNone: break;
      case Kind::kU8: s.*(field.u8) = static_cast<uint8_t>(v); break;
      case Kind::kU16: s.*(field.u16) = static_cast<uint16_t>(v); break;
      case Kind::kU32: s.*(field.u32) = static_cast<uint32_t>(v); break;
      case Kind::kI8: s.*(field.i8) = static_cast<int8_t>(v); break;
      case Kind::kI16: s.*(field.i16) = static_cast<int16_t>(v); break;
      case Kind::kI32: s.*(field.i32) = static_cast<int32_t>(v); break;
    }
  }
  // The smallest and largest value the member can hold.
  constexpr int64_t holds_min() const {
    switch (kind) {
      case Kind::kI8: return -128;
      case Kind::kI16: return -32768;
      case Kind::kI32: return -2147483647 - 1;
      default: return 0;
    }
  }
  constexpr int64_t holds_max() const {
    switch (kind) {
      case Kind::kU8: return 0xFF;
      case Kind::kU16: return 0xFFFF;
      case Kind::kU32: return 0xFFFFFFFF;
      case Kind::kI8: return 127;
      case Kind::kI16: return 32767;
      case Kind::kI32: return 2147483647;
      default: return 0;
    }
  }
};

}  // namespace ftsmc::canopen::od

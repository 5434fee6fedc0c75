#include "ftsmc/motion/config.hpp"

#include <cstring>

namespace ftsmc::motion {

namespace {

struct Counter {
  size_t n = 0;
  template <class T>
  constexpr void operator()(T&) { ++n; }
};
constexpr size_t count_fields() {
  Config c;
  Counter k;
  visit_fields(c, k);
  return k.n;
}
static_assert(count_fields() == kConfigFields, "kConfigFields counts visit_fields()");

uint32_t bits(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}
uint32_t bits(int32_t x) { return static_cast<uint32_t>(x); }
uint32_t bits(law::NtsmcLayer x) { return static_cast<uint32_t>(x); }

void set(float& x, uint32_t u) { std::memcpy(&x, &u, sizeof x); }
void set(int32_t& x, uint32_t u) { x = static_cast<int32_t>(u); }
// Any byte value is carried; validate() rejects an unknown layer.
void set(law::NtsmcLayer& x, uint32_t u) { x = static_cast<law::NtsmcLayer>(static_cast<uint8_t>(u)); }

}  // namespace

void encode(const Config& c, uint8_t (&out)[kConfigBytes]) {
  size_t off = 0;
  visit_fields(c, [&](const auto& field) {
    const uint32_t u = bits(field);
    for (int i = 0; i < 4; ++i) out[off + static_cast<size_t>(i)] = static_cast<uint8_t>(u >> (8 * i));
    off += 4;
  });
}

bool decode(const uint8_t* in, size_t len, Config& c) {
  if (len != kConfigBytes) return false;
  Config d = c;
  size_t off = 0;
  visit_fields(d, [&](auto& field) {
    uint32_t u = 0;
    for (int i = 0; i < 4; ++i) u |= static_cast<uint32_t>(in[off + static_cast<size_t>(i)]) << (8 * i);
    set(field, u);
    off += 4;
  });
  c = d;
  return true;
}

}  // namespace ftsmc::motion

// Non-volatile storage of one record: bytes in, bytes out. The caller owns
// the meaning of the payload (e.g. the controller's configuration) and its
// version number; this header owns the framing, the checksum and the
// power-loss rule. No heap, fixed maximum size, header-only.
//
// Record (little-endian, kRecordHeaderBytes + length bytes):
//   offset 0  magic     u32  kRecordMagic
//   offset 4  version   u16  the caller's payload version
//   offset 6  length    u16  payload bytes, 0..kRecordMaxPayload
//   offset 8  sequence  u32  incremented by every save
//   offset 12 crc       u32  CRC-32 (IEEE 802.3, reflected, init and final
//                            xor 0xFFFFFFFF) of bytes 0..11 and the payload
//   offset 16 payload
// A record is valid only if magic, version, length and CRC all match; a
// caller that gets anything but kOk from load() uses its defaults.
//
// RecordStore<Slots> keeps the record in two slots (A/B). save() writes the
// slot that does not hold the newest valid record, with sequence + 1, and
// never touches the other one: a power loss during a save leaves either the
// new record or the previous one (or, before the first save, nothing), never
// a half record that validates. load() returns the valid record with the
// highest sequence (wrapping compare).
//
// A Slots backend provides, for slot 0 and 1 of kSlotBytes each:
//   static constexpr size_t kSlotBytes;        // >= kRecordHeaderBytes + payload
//   bool read(uint8_t slot, size_t offset, uint8_t* dst, size_t n);
//   bool erase(uint8_t slot);                  // every byte reads 0xFF afterwards
//   bool program(uint8_t slot, size_t offset, const uint8_t* src, size_t n);
// MemorySlots<N> below is the in-memory backend for host tests and for
// boards without storage; the STM32G4 flash pages are another.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ftsmc::hal {

constexpr uint32_t kRecordMagic = 0x5246544Du;  // "MTFR" in memory: ftsmc record
constexpr size_t kRecordHeaderBytes = 16;
constexpr size_t kRecordMaxPayload = 512;

enum class StorageStatus : uint8_t {
  kOk = 0,
  kEmpty = 1,          // no record in either slot (erased storage): use defaults
  kCorrupt = 2,        // a record with our magic whose length or CRC is wrong: use defaults
  kForeign = 3,        // neither empty nor ours (another magic or another version): use defaults
  kTooLarge = 4,       // payload above kRecordMaxPayload or the slot size, or caller buffer too small
  kBackendFailed = 5,  // read, erase or program reported an error; nothing is known to be saved
};

constexpr const char* to_string(StorageStatus s) {
  switch (s) {
    case StorageStatus::kOk: return "ok";
    case StorageStatus::kEmpty: return "empty";
    case StorageStatus::kCorrupt: return "corrupt";
    case StorageStatus::kForeign: return "foreign";
    case StorageStatus::kTooLarge: return "too_large";
    case StorageStatus::kBackendFailed: return "backend_failed";
  }
  return "unknown";
}

// CRC-32 as in IEEE 802.3 / zlib (check value of "123456789": 0xCBF43926),
// bitwise: no table in flash. `crc` chains calls (start with 0).
constexpr uint32_t crc32(const uint8_t* p, size_t n, uint32_t crc = 0) {
  crc = ~crc;
  for (size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

namespace record_detail {
constexpr void put32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
constexpr uint32_t get32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}
constexpr uint16_t get16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
}  // namespace record_detail

struct RecordInfo {
  uint16_t length = 0;
  uint32_t sequence = 0;
};

// The header of a record: bytes 0..11 filled, CRC over them and the payload.
constexpr void encode_record_header(uint8_t* h, uint16_t version, uint16_t length, uint32_t sequence,
                                    const uint8_t* payload) {
  record_detail::put32(h, kRecordMagic);
  h[4] = static_cast<uint8_t>(version);
  h[5] = static_cast<uint8_t>(version >> 8);
  h[6] = static_cast<uint8_t>(length);
  h[7] = static_cast<uint8_t>(length >> 8);
  record_detail::put32(h + 8, sequence);
  record_detail::put32(h + 12, crc32(payload, length, crc32(h, 12)));
}

template <class Slots>
class RecordStore {
 public:
  static_assert(Slots::kSlotBytes >= kRecordHeaderBytes, "a slot must hold at least a header");
  static constexpr size_t kMaxPayload = (Slots::kSlotBytes - kRecordHeaderBytes) < kRecordMaxPayload
                                            ? (Slots::kSlotBytes - kRecordHeaderBytes)
                                            : kRecordMaxPayload;

  RecordStore(Slots& slots, uint16_t version) : slots_(slots), version_(version) {}

  // The newest valid record into `out` (capacity `cap`), its length in
  // `len`. Anything but kOk: `out` holds no record; use the defaults. When
  // one slot is valid and the other not, kOk (the status says what the
  // caller gets, not what the other slot holds: newest_status() does).
  StorageStatus load(uint8_t* out, size_t cap, size_t& len) {
    len = 0;
    Scan s[2];
    for (uint8_t k = 0; k < 2; ++k) s[k] = scan(k);
    const int best = newest(s);
    if (best < 0) return worst(s[0].status, s[1].status);
    if (s[best].info.length > cap) return StorageStatus::kTooLarge;
    if (!slots_.read(static_cast<uint8_t>(best), kRecordHeaderBytes, out, s[best].info.length)) {
      return StorageStatus::kBackendFailed;
    }
    len = s[best].info.length;
    return StorageStatus::kOk;
  }

  // Saves `n` bytes as the newest record, into the slot that does not hold
  // the current newest valid one. kOk only after the record was programmed
  // and read back valid.
  StorageStatus save(const uint8_t* payload, size_t n) {
    if (n > kMaxPayload) return StorageStatus::kTooLarge;
    Scan s[2];
    for (uint8_t k = 0; k < 2; ++k) s[k] = scan(k);
    const int cur = newest(s);
    const uint8_t slot = cur == 0 ? 1 : 0;
    const uint32_t seq = cur < 0 ? 1u : s[cur].info.sequence + 1u;
    uint8_t h[kRecordHeaderBytes] = {};
    encode_record_header(h, version_, static_cast<uint16_t>(n), seq, payload);
    // Payload first, header last: an interrupted save leaves a slot whose
    // magic is still erased (0xFF) or whose CRC fails, never a valid one.
    if (!slots_.erase(slot)) return StorageStatus::kBackendFailed;
    if (n > 0 && !slots_.program(slot, kRecordHeaderBytes, payload, n)) return StorageStatus::kBackendFailed;
    if (!slots_.program(slot, 0, h, kRecordHeaderBytes)) return StorageStatus::kBackendFailed;
    const Scan check = scan(slot);
    if (check.status != StorageStatus::kOk || check.info.sequence != seq) return StorageStatus::kBackendFailed;
    return StorageStatus::kOk;
  }

  // What slot k holds (kOk, kEmpty, kCorrupt, kForeign, kBackendFailed).
  StorageStatus slot_status(uint8_t k) { return scan(k).status; }

 private:
  struct Scan {
    StorageStatus status = StorageStatus::kEmpty;
    RecordInfo info;
  };

  Scan scan(uint8_t k) {
    Scan r;
    uint8_t h[kRecordHeaderBytes] = {};
    if (!slots_.read(k, 0, h, kRecordHeaderBytes)) {
      r.status = StorageStatus::kBackendFailed;
      return r;
    }
    bool erased = true;
    for (uint8_t b : h) erased = erased && b == 0xFFu;
    if (erased) return r;  // kEmpty
    if (record_detail::get32(h) != kRecordMagic || record_detail::get16(h + 4) != version_) {
      r.status = StorageStatus::kForeign;
      return r;
    }
    const uint16_t len = record_detail::get16(h + 6);
    if (len > kMaxPayload) {
      r.status = StorageStatus::kCorrupt;
      return r;
    }
    uint32_t crc = crc32(h, 12);
    uint8_t chunk[32] = {};
    for (size_t off = 0; off < len; off += sizeof(chunk)) {
      const size_t m = (len - off) < sizeof(chunk) ? (len - off) : sizeof(chunk);
      if (!slots_.read(k, kRecordHeaderBytes + off, chunk, m)) {
        r.status = StorageStatus::kBackendFailed;
        return r;
      }
      crc = crc32(chunk, m, crc);
    }
    if (crc != record_detail::get32(h + 12)) {
      r.status = StorageStatus::kCorrupt;
      return r;
    }
    r.status = StorageStatus::kOk;
    r.info.length = len;
    r.info.sequence = record_detail::get32(h + 8);
    return r;
  }

  // Index of the valid slot with the newer sequence (wrapping), or -1.
  static int newest(const Scan (&s)[2]) {
    const bool a = s[0].status == StorageStatus::kOk, b = s[1].status == StorageStatus::kOk;
    if (a && b) return static_cast<int32_t>(s[1].info.sequence - s[0].info.sequence) > 0 ? 1 : 0;
    if (a) return 0;
    if (b) return 1;
    return -1;
  }
  // Neither slot valid: the more telling of the two statuses.
  static StorageStatus worst(StorageStatus a, StorageStatus b) {
    auto rank = [](StorageStatus s) {
      switch (s) {
        case StorageStatus::kBackendFailed: return 4;
        case StorageStatus::kCorrupt: return 3;
        case StorageStatus::kForeign: return 2;
        default: return 1;  // kEmpty
      }
    };
    return rank(a) >= rank(b) ? a : b;
  }

  Slots& slots_;
  uint16_t version_;
};

// Two slots of N bytes in RAM, with flash semantics: erase sets 0xFF,
// program can only clear bits (AND), as NOR flash does. For tests and for
// boards without storage (the record lives until reset). `fail_after` cuts
// the power: once that many more bytes have been programmed, every further
// byte is dropped and the operation reports failure (a test's power loss).
template <size_t N>
struct MemorySlots {
  static constexpr size_t kSlotBytes = N;
  uint8_t bytes[2][N];
  int64_t fail_after = -1;  // < 0: never

  MemorySlots() {
    for (auto& s : bytes) {
      for (uint8_t& b : s) b = 0xFFu;
    }
  }
  bool read(uint8_t slot, size_t offset, uint8_t* dst, size_t n) {
    if (slot > 1 || offset > N || n > N - offset) return false;
    for (size_t i = 0; i < n; ++i) dst[i] = bytes[slot][offset + i];
    return true;
  }
  bool erase(uint8_t slot) {
    if (slot > 1) return false;
    for (uint8_t& b : bytes[slot]) b = 0xFFu;
    return true;
  }
  bool program(uint8_t slot, size_t offset, const uint8_t* src, size_t n) {
    if (slot > 1 || offset > N || n > N - offset) return false;
    for (size_t i = 0; i < n; ++i) {
      if (fail_after == 0) return false;
      if (fail_after > 0) --fail_after;
      bytes[slot][offset + i] = static_cast<uint8_t>(bytes[slot][offset + i] & src[i]);
    }
    return true;
  }
};

}  // namespace ftsmc::hal

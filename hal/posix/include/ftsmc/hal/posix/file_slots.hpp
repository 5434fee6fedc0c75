// The host's storage backend for hal::RecordStore (hal/storage.hpp): the two
// slots of N bytes each in one file, slot k at offset k * N, for
// `ftsmc-controller --store FILE`. POSIX only (host builds).
//
// It keeps the flash semantics of the other backends, so that the record
// store's power-loss rule holds unchanged: bytes past the end of the file
// (or of a file that does not exist) read as erased (0xFF), erase() writes
// 0xFF over the slot, program() can only clear bits (it writes old AND new).
// Every write is followed by fsync(): a save that reported success is on the
// disk. An I/O error, a path that cannot be opened for writing, or a path
// that is not a regular file makes the operation return false, which the
// record store reports as StorageStatus::kBackendFailed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace ftsmc::hal::posix {

namespace file_slots_detail {
// The file's bytes [offset, offset + n) into dst; missing bytes read 0xFF.
bool read_erased_past_end(const std::string& path, size_t offset, uint8_t* dst, size_t n);
// Writes n bytes at offset (creating the file, mode 0644) and fsyncs.
bool write_synced(const std::string& path, size_t offset, const uint8_t* src, size_t n);
}  // namespace file_slots_detail

template <size_t N>
class FileSlots {
 public:
  static constexpr size_t kSlotBytes = N;

  explicit FileSlots(std::string path) : path_(std::move(path)) {}
  const std::string& path() const { return path_; }

  bool read(uint8_t slot, size_t offset, uint8_t* dst, size_t n) {
    if (slot > 1 || offset > N || n > N - offset) return false;
    return file_slots_detail::read_erased_past_end(path_, slot * N + offset, dst, n);
  }
  bool erase(uint8_t slot) {
    if (slot > 1) return false;
    uint8_t ff[N];
    for (uint8_t& b : ff) b = 0xFFu;
    return file_slots_detail::write_synced(path_, slot * N, ff, N);
  }
  bool program(uint8_t slot, size_t offset, const uint8_t* src, size_t n) {
    if (slot > 1 || offset > N || n > N - offset) return false;
    uint8_t cur[N];
    if (!file_slots_detail::read_erased_past_end(path_, slot * N + offset, cur, n)) return false;
    for (size_t i = 0; i < n; ++i) cur[i] = static_cast<uint8_t>(cur[i] & src[i]);
    return file_slots_detail::write_synced(path_, slot * N + offset, cur, n);
  }

 private:
  std::string path_;
};

}  // namespace ftsmc::hal::posix

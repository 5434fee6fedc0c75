// A model of the STM32G4 flash interface for host tests (RM0440 chapter 3,
// written from the manual's rules, not from the driver): FLASH_CR locked
// after reset until KEY1 then KEY2 reach FLASH_KEYR (a wrong key locks it
// until reset); page erase (PER, PNB, BKER, STRT) sets the page to 0xFF;
// programming (PG) takes two 32-bit writes to one 8-byte aligned double
// word, which must be erased (PROGERR otherwise); a misaligned first word
// or a second word elsewhere is PGAERR, a write without PG is PGSERR, a
// write-protected page WRPERR; a CR write abandons a half double word; SR
// error flags are write-1-to-clear. BSY
// never reads 1 (operations complete at once). Power cut: after
// `double_words_left` programmed double words (or erases) the supply is
// gone: the operation in progress leaves a torn double word and nothing
// more is written; reset() is the next power-up (registers at reset,
// memory kept).
#pragma once

#include <cstdint>
#include <set>
#include <vector>

#include "ftsmc/hal/stm32g4/flash_pages.hpp"

namespace flash_model {

using ftsmc::hal::stm32g4::FlashRegisters;
namespace f = ftsmc::hal::stm32g4::flash;

struct Model {
  static constexpr uint32_t kBytes = 256 * f::kPageBytes;  // 512 KB, two banks
  std::vector<uint8_t> mem = std::vector<uint8_t>(kBytes, 0xFFu);
  FlashRegisters regs{};
  std::set<uint32_t> protected_pages;
  int64_t double_words_left = -1;  // < 0: power never cut
  bool powered = true;
  uint32_t erases = 0, double_words = 0;

  Model() { reset(); }
  void reset() {
    regs = FlashRegisters{};
    regs.CR = 0xC0000000u;  // LOCK | OPTLOCK
    key_state_ = 0;
    key_locked_ = false;
    pending_ = false;
    powered = true;
  }

  uint32_t read_reg(volatile uint32_t FlashRegisters::*m) const { return regs.*m; }
  void write_reg(volatile uint32_t FlashRegisters::*m, uint32_t v) {
    if (!powered) return;
    if (m == &FlashRegisters::KEYR) return write_key(v);
    if (m == &FlashRegisters::SR) {
      regs.SR = regs.SR & ~(v & (f::kSrErrors | f::kSrEop));
      return;
    }
    if (m == &FlashRegisters::CR) return write_cr(v);
  }
  uint32_t read_word(uint32_t offset) const {
    uint32_t w = 0;
    for (uint32_t i = 0; i < 4; ++i) w |= static_cast<uint32_t>(mem[offset + i]) << (8 * i);
    return w;
  }
  void write_word(uint32_t offset, uint32_t v) {
    if (!powered) return;
    if ((regs.CR & f::kCrPg) == 0 || (regs.CR & f::kCrLock)) {
      regs.SR |= f::kSrPgserr;
      return;
    }
    if (!pending_) {
      if (offset % 8 != 0) {
        regs.SR |= f::kSrPgaerr;
        return;
      }
      pending_ = true;
      first_offset_ = offset;
      first_word_ = v;
      return;
    }
    pending_ = false;
    if (offset != first_offset_ + 4) {
      regs.SR |= f::kSrPgaerr;
      return;
    }
    const uint32_t at = first_offset_;
    if (protected_pages.count(at / f::kPageBytes)) {
      regs.SR |= f::kSrWrperr;
      return;
    }
    for (uint32_t i = 0; i < 8; ++i) {
      if (mem[at + i] != 0xFFu) {
        regs.SR |= f::kSrProgerr;
        return;
      }
    }
    if (cut()) {  // torn: some bits of the double word cleared
      for (uint32_t i = 0; i < 8; i += 2) mem[at + i] = static_cast<uint8_t>(first_word_ >> (8 * (i % 4)));
      return;
    }
    for (uint32_t i = 0; i < 4; ++i) {
      mem[at + i] = static_cast<uint8_t>(first_word_ >> (8 * i));
      mem[at + 4 + i] = static_cast<uint8_t>(v >> (8 * i));
    }
    ++double_words;
  }

 private:
  int key_state_ = 0;
  bool key_locked_ = false;
  bool pending_ = false;
  uint32_t first_offset_ = 0, first_word_ = 0;

  bool cut() {
    if (double_words_left < 0) return false;
    if (double_words_left == 0) {
      powered = false;
      return true;
    }
    --double_words_left;
    return false;
  }

  void write_key(uint32_t v) {
    if (key_locked_ || (regs.CR & f::kCrLock) == 0) {  // a key while unlocked is a wrong sequence too
      key_locked_ = true;
      regs.CR |= f::kCrLock;
      return;
    }
    if (key_state_ == 0 && v == f::kKey1) {
      key_state_ = 1;
    } else if (key_state_ == 1 && v == f::kKey2) {
      key_state_ = 0;
      regs.CR &= ~f::kCrLock;
    } else {
      key_locked_ = true;  // locked until reset
    }
  }

  void write_cr(uint32_t v) {
    if (regs.CR & f::kCrLock) return;  // FLASH_CR is write-protected while locked
    pending_ = false;                   // a half double word is abandoned
    regs.CR = (regs.CR & 0x40000000u) | (v & ~f::kCrStrt);
    if ((v & f::kCrStrt) && (v & f::kCrPer)) {
      const uint32_t page = ((v >> f::kCrPnbPos) & 0x7Fu) + ((v & f::kCrBker) ? f::kPagesPerBank : 0u);
      if (protected_pages.count(page)) {
        regs.SR |= f::kSrWrperr;
        return;
      }
      if (cut()) {  // half erased
        for (uint32_t i = 0; i < f::kPageBytes / 2; ++i) mem[page * f::kPageBytes + i] = 0xFFu;
        return;
      }
      for (uint32_t i = 0; i < f::kPageBytes; ++i) mem[page * f::kPageBytes + i] = 0xFFu;
      ++erases;
    }
  }
};

struct Io {
  Model* m;
  uint32_t read_reg(volatile uint32_t FlashRegisters::*r) const { return m->read_reg(r); }
  void write_reg(volatile uint32_t FlashRegisters::*r, uint32_t v) const { m->write_reg(r, v); }
  uint32_t read_word(uint32_t offset) const { return m->read_word(offset); }
  void write_word(uint32_t offset, uint32_t v) const { m->write_word(offset, v); }
};

}  // namespace flash_model

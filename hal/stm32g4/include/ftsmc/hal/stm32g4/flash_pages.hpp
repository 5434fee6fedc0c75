// Two pages of the STM32G4's internal flash as the two slots of a
// hal::RecordStore (hal/storage.hpp). Register-level, no vendor HAL; the
// flash interface as RM0440 chapter 3 "Embedded flash memory" documents it:
// unlock by writing KEY1 then KEY2 to FLASH_KEYR (a wrong sequence locks
// FLASH_CR until reset), page erase (CR.PER with the page number in PNB and
// the bank in BKER, then STRT), double-word programming (CR.PG, then two
// 32-bit writes to an 8-byte aligned, erased double word), BSY polled and
// the SR error flags checked (and cleared, write 1) around every operation.
// Dual-bank mode (OPTR.DBANK = 1, the factory setting on the 512 KB parts):
// 2 KB pages, 128 per bank, bank 2 from 0x08040000.
//
// UNTESTED ON SILICON. The host tests run it against a model of the flash
// interface (tests/unit/flash_model.hpp): erase to 0xFF, programming only
// of erased double words, alignment, sequence and write-protection errors,
// a power cut after any double word. A read of the bank being erased or
// programmed stalls the CPU until the operation ends: slots in bank 2 while
// the code runs from bank 1 avoid that. The caller disables interrupts that
// could touch flash. Register offsets and bit positions are RM0440's (the
// same in ST's CMSIS headers of the family); the host tests do not yet
// compare them with stm32g474xx.h.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ftsmc::hal::stm32g4 {

// FLASH registers (RM0440 chapter 3, base 0x40022000).
struct FlashRegisters {
  volatile uint32_t ACR;      // 0x00 access control
  volatile uint32_t PDKEYR;   // 0x04 power-down key
  volatile uint32_t KEYR;     // 0x08 key
  volatile uint32_t OPTKEYR;  // 0x0C option key
  volatile uint32_t SR;       // 0x10 status
  volatile uint32_t CR;       // 0x14 control
  volatile uint32_t ECCR;     // 0x18 ECC
};
static_assert(offsetof(FlashRegisters, KEYR) == 0x08, "FLASH_KEYR");
static_assert(offsetof(FlashRegisters, SR) == 0x10, "FLASH_SR");
static_assert(offsetof(FlashRegisters, CR) == 0x14, "FLASH_CR");

namespace flash {
constexpr uint32_t kKey1 = 0x45670123u;
constexpr uint32_t kKey2 = 0xCDEF89ABu;
// FLASH_SR
constexpr uint32_t kSrEop = 1u << 0, kSrOperr = 1u << 1, kSrProgerr = 1u << 3, kSrWrperr = 1u << 4,
                   kSrPgaerr = 1u << 5, kSrSizerr = 1u << 6, kSrPgserr = 1u << 7, kSrMiserr = 1u << 8,
                   kSrFasterr = 1u << 9, kSrBsy = 1u << 16;
constexpr uint32_t kSrErrors =
    kSrOperr | kSrProgerr | kSrWrperr | kSrPgaerr | kSrSizerr | kSrPgserr | kSrMiserr | kSrFasterr;
// FLASH_CR
constexpr uint32_t kCrPg = 1u << 0, kCrPer = 1u << 1, kCrPnbPos = 3, kCrPnbMask = 0x7Fu, kCrBker = 1u << 11,
                   kCrStrt = 1u << 16, kCrLock = 1u << 31;
constexpr uint32_t kPageBytes = 2048;  // dual-bank mode
constexpr uint32_t kPagesPerBank = 128;
constexpr uint32_t kDoubleWordBytes = 8;
constexpr uint32_t kPollLimit = 10000000;  // bounded BSY polls (a page erase takes milliseconds)
}  // namespace flash

// Io for the MCU: the registers and the flash array itself (memory-mapped
// at 0x08000000; a program operation is two 32-bit stores into it).
struct FlashMmio {
  FlashRegisters* regs;
  volatile uint32_t* array;  // 0x08000000
  uint32_t read_reg(volatile uint32_t FlashRegisters::*m) const { return regs->*m; }
  void write_reg(volatile uint32_t FlashRegisters::*m, uint32_t v) const { regs->*m = v; }
  uint32_t read_word(uint32_t offset) const { return array[offset / 4u]; }
  void write_word(uint32_t offset, uint32_t v) const { array[offset / 4u] = v; }
};

template <class Io>
class FlashPageSlots {
 public:
  static constexpr size_t kSlotBytes = flash::kPageBytes;

  // page_a, page_b: linear page numbers 0..255 (page / 128 is the bank).
  FlashPageSlots(Io io, uint16_t page_a, uint16_t page_b) : io_(io), page_{page_a, page_b} {}

  bool read(uint8_t slot, size_t offset, uint8_t* dst, size_t n) const {
    if (slot > 1 || offset > kSlotBytes || n > kSlotBytes - offset) return false;
    const uint32_t base = page_[slot] * flash::kPageBytes;
    for (size_t i = 0; i < n; ++i) {
      const uint32_t at = base + static_cast<uint32_t>(offset + i);
      dst[i] = static_cast<uint8_t>(io_.read_word(at & ~3u) >> (8u * (at & 3u)));
    }
    return true;
  }

  bool erase(uint8_t slot) {
    if (slot > 1 || !begin()) return false;
    const uint32_t p = page_[slot];
    const uint32_t cr = flash::kCrPer | ((p % flash::kPagesPerBank) << flash::kCrPnbPos) |
                        ((p / flash::kPagesPerBank) != 0 ? flash::kCrBker : 0u);
    io_.write_reg(&FlashRegisters::CR, cr);
    io_.write_reg(&FlashRegisters::CR, cr | flash::kCrStrt);
    const bool ok = wait_idle() && (io_.read_reg(&FlashRegisters::SR) & flash::kSrErrors) == 0;
    end();
    return ok;
  }

  // Programs n bytes at `offset` (a multiple of 8) as whole double words;
  // the bytes after n in the last double word are written 0xFF (unchanged
  // erased flash), so that double word is still programmed only once.
  bool program(uint8_t slot, size_t offset, const uint8_t* src, size_t n) {
    if (slot > 1 || offset > kSlotBytes || n > kSlotBytes - offset || !begin()) return false;
    io_.write_reg(&FlashRegisters::CR, flash::kCrPg);
    const uint32_t base = page_[slot] * flash::kPageBytes + static_cast<uint32_t>(offset);
    bool ok = true;
    for (size_t k = 0; k < n && ok; k += flash::kDoubleWordBytes) {
      uint32_t w[2] = {0xFFFFFFFFu, 0xFFFFFFFFu};
      for (size_t i = 0; i < flash::kDoubleWordBytes && k + i < n; ++i) {
        const uint32_t shift = 8u * (i % 4u);
        w[i / 4u] = (w[i / 4u] & ~(0xFFu << shift)) | (static_cast<uint32_t>(src[k + i]) << shift);
      }
      io_.write_word(base + static_cast<uint32_t>(k), w[0]);
      io_.write_word(base + static_cast<uint32_t>(k) + 4u, w[1]);
      ok = wait_idle() && (io_.read_reg(&FlashRegisters::SR) & flash::kSrErrors) == 0;
    }
    end();
    return ok;
  }

  // SR error flags of the last failed operation (0 = none).
  uint32_t last_errors() const { return last_errors_; }

 private:
  // Unlock (KEY1, KEY2 if locked), wait for no operation, clear old flags.
  bool begin() {
    if (io_.read_reg(&FlashRegisters::CR) & flash::kCrLock) {
      io_.write_reg(&FlashRegisters::KEYR, flash::kKey1);
      io_.write_reg(&FlashRegisters::KEYR, flash::kKey2);
      if (io_.read_reg(&FlashRegisters::CR) & flash::kCrLock) return false;
    }
    if (!wait_idle()) return false;
    io_.write_reg(&FlashRegisters::SR, flash::kSrErrors | flash::kSrEop);
    return true;
  }
  // Keep the error flags for last_errors(), clear PG/PER, lock again.
  void end() {
    last_errors_ = io_.read_reg(&FlashRegisters::SR) & flash::kSrErrors;
    io_.write_reg(&FlashRegisters::CR, 0);
    io_.write_reg(&FlashRegisters::CR, flash::kCrLock);
  }
  bool wait_idle() const {
    for (uint32_t i = 0; i < flash::kPollLimit; ++i) {
      if ((io_.read_reg(&FlashRegisters::SR) & flash::kSrBsy) == 0) return true;
    }
    return false;
  }

  Io io_;
  uint16_t page_[2];
  uint32_t last_errors_ = 0;
};

}  // namespace ftsmc::hal::stm32g4

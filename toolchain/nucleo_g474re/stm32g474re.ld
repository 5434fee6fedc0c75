/* STM32G474RE on the NUCLEO-G474RE: memory map from ST's stm32g474xx.h and
 * RM0440 2.2.2:
 *   0x08000000  flash, 512 KiB (FLASH_BASE); the vector table at its start
 *               is where the core fetches it after reset (boot from main flash)
 *   0x20000000  SRAM1, 80 KiB (SRAM1_BASE), followed without a gap by
 *   0x20014000  SRAM2, 16 KiB (SRAM2_BASE): 96 KiB of contiguous RAM.
 *   (CCM SRAM, 32 KiB at 0x10000000, is not used.)
 * The sections are those of the QEMU images' script (mps2_an386.ld).
 */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 512K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 96K
}

/* Main stack at the top of RAM, 8 KiB reserved: the link fails if data +
 * bss + stack do not fit. A cycle preempted by the deepest interrupt takes
 * cycle_stack_with_isr_max (toolchain/budgets.txt) at most. */
_stack_size = 0x2000;

SECTIONS
{
  .isr_vector : ALIGN(4)
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text : ALIGN(4)
  {
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7) *(.glue_7t) *(.vfp11_veneer) *(.v4_bx)
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .preinit_array : ALIGN(4)
  {
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
  } > FLASH
  .init_array : ALIGN(4)
  {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  .data : ALIGN(4)
  {
    __data_start__ = .;
    *(.data .data.* .gnu.linkonce.d.*)
    . = ALIGN(4);
    __data_end__ = .;
  } > RAM AT > FLASH
  __data_load__ = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    __bss_start__ = .;
    *(.bss .bss.* .gnu.linkonce.b.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > RAM

  .stack (NOLOAD) : ALIGN(8)
  {
    . = . + _stack_size;
  } > RAM
  __stack_top__ = ORIGIN(RAM) + LENGTH(RAM);
  ASSERT(__bss_end__ + _stack_size <= __stack_top__, "RAM overflow")
  ASSERT(ADDR(.isr_vector) == ORIGIN(FLASH), "vector table not at the start of flash")

  /DISCARD/ : { *(.note.GNU-stack) *(.gnu_debuglink) }
}

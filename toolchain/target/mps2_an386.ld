/* QEMU mps2-an386 (Cortex-M4F, ARM AN386), memory map as modelled by
 * qemu/hw/arm/mps2.c for AN385/AN386/AN500:
 *   0x00000000 .. 0x003fffff  ZBT SSRAM1 (4 MiB), vector table at 0 (VTOR
 *                             reset value); used as "flash" here
 *   0x20000000 .. 0x203fffff  ZBT SSRAM 2&3 (4 MiB); data, bss, stack
 * QEMU loads the ELF's PT_LOAD segments with -kernel, so .data's load image
 * (LMA in FLASH) is copied to RAM by the startup code as on a real part.
 * The same map serves mps2-an500 (Cortex-M7).
 */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* Main stack at the top of RAM; its size is reserved so that the link fails
 * if data + bss + stack do not fit. */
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

  /DISCARD/ : { *(.note.GNU-stack) *(.gnu_debuglink) }
}

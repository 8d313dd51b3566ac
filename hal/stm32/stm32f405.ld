/* STM32F405xG: 1 MiB flash, 128 KiB SRAM (SRAM1 + SRAM2, contiguous) and 64 KiB CCM (RM0090 section 2.3).
   QEMU's netduinoplus2 maps flash and SRAM at the same addresses but no CCM, so nothing the emulator image needs
   lives in CCM: the stack and the fault record sit at the top of SRAM. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  CCM   (rw)  : ORIGIN = 0x10000000, LENGTH = 64K
}

_noinit_size = 256;
_estack = ORIGIN(RAM) + LENGTH(RAM) - _noinit_size;
_min_stack = 8K;

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  .data :
  {
    . = ALIGN(4);
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH
  _sidata = LOADADDR(.data);

  /* > RAM AT > RAM: a .bss with a flash load address makes QEMU's loader zero-fill flash. */
  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    _sbss = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM AT > RAM

  ASSERT(_ebss + _min_stack <= _estack, "RAM: data + bss leave less than _min_stack for the stack")

  /* Survives a reset (the startup neither copies nor zeroes it): the fault record. */
  .noinit _estack (NOLOAD) :
  {
    *(.noinit .noinit.*)
  } > RAM
  ASSERT(SIZEOF(.noinit) <= _noinit_size, ".noinit larger than its reserve")

  .ccm (NOLOAD) : { *(.ccm .ccm.*) } > CCM

  /DISCARD/ : { *(.ARM.attributes) }
}

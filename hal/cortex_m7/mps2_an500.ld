/* Cortex-M7 on QEMU's mps2-an500: code and constants at 0x00000000, RAM at 0x20000000, 4 MiB each.
 * The stack is the top kStackSize of RAM (painted at start-up to measure its depth); there is no
 * heap: _sbrk traps (see startup.cpp). */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

_stack_size = 64K;

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : {
    *(.text*)
    KEEP(*(.init)) KEEP(*(.fini))
  } > FLASH
  .rodata : { *(.rodata*) } > FLASH
  /* Test data (the golden workload), kept apart so the size report can tell it from the firmware. */
  .workload : { KEEP(*(.workload)) } > FLASH
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx*) __exidx_end = .; } > FLASH
  .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array)) PROVIDE_HIDDEN(__preinit_array_end = .); } > FLASH
  .init_array : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array)) PROVIDE_HIDDEN(__init_array_end = .); } > FLASH
  .fini_array : { PROVIDE_HIDDEN(__fini_array_start = .); KEEP(*(.fini_array)) PROVIDE_HIDDEN(__fini_array_end = .); } > FLASH

  _sidata = LOADADDR(.data);
  .data : ALIGN(8) { _sdata = .; *(.data*) . = ALIGN(8); _edata = .; } > RAM AT > FLASH
  .bss (NOLOAD) : ALIGN(8) { _sbss = .; __bss_start__ = .; *(.bss*) *(COMMON) . = ALIGN(8); _ebss = .; __bss_end__ = .; } > RAM
  .stack (NOLOAD) : ALIGN(8) { _sstack = .; . += _stack_size; _estack = .; } > RAM
  end = .;
  __end__ = .;
}

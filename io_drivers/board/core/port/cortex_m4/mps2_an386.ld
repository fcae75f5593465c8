/* Memory map of QEMU's mps2-an386 (Cortex-M4F): code and data in SSRAM1 at 0, the stack at the top of
   SSRAM2/3. For a real MCU (e.g. an STM32F4 at 168 MHz) use its own linker script: flash at
   0x08000000, SRAM at 0x20000000; the core needs no heap and a few hundred bytes of stack. */
MEMORY {
  CODE (rwx) : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rw)  : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(Reset_Handler)
SECTIONS {
  .text : {
    KEEP(*(.vectors))
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > CODE
  .data : { *(.data .data.*) . = ALIGN(4); } > CODE
  .bss (NOLOAD) : { __bss_start = .; *(.bss .bss.* COMMON) . = ALIGN(4); __bss_end = .; } > RAM
  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
  /DISCARD/ : { *(.ARM.exidx*) *(.ARM.extab*) *(.comment) }
}

/* The sections of every mps2-an386 image; included after a MEMORY block that defines
 * FLASH and RAM (firmware.ld: the budget of a small Cortex-M4F, pil.ld: the board's SSRAM).
 *
 * There is no heap: no .heap section, no `end` or `__heap_start` symbol for an _sbrk to grow
 * from. An allocation cannot link: operator new and _sbrk (what newlib's malloc calls) are
 * defined in no_heap.cpp to reference symbols that exist nowhere, named after the cause.
 */
ENTRY(Reset_Handler)

SECTIONS
{
  .vectors : ALIGN(128) {
    KEEP(*(.vectors))
  } > FLASH

  .text : {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  /* Unwind tables from libgcc's helpers; the firmware itself has no exceptions. */
  .ARM.exidx : {
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
  } > FLASH

  .init_array : {
    . = ALIGN(4);
    flyshift_init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    flyshift_init_array_end = .;
  } > FLASH

  .data : {
    . = ALIGN(4);
    flyshift_data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    flyshift_data_end = .;
  } > RAM AT > FLASH
  flyshift_data_load = LOADADDR(.data);

  .bss (NOLOAD) : {
    . = ALIGN(4);
    flyshift_bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    flyshift_bss_end = .;
  } > RAM

  /* The main stack takes the rest of RAM, at least flyshift_min_stack bytes. */
  .stack (NOLOAD) : {
    . = ALIGN(8);
    flyshift_stack_limit = .;
    . = ORIGIN(RAM) + LENGTH(RAM);
    flyshift_stack_top = .;
  } > RAM
  /* The reset handler paints the stack up to here, clear of its own frame. */
  flyshift_stack_paint_end = flyshift_stack_top - 256;

  /DISCARD/ : {
    *(.heap .heap.*)
    *(.fini_array .fini_array.*)
  }
}

ASSERT(flyshift_stack_top - flyshift_stack_limit >= flyshift_min_stack,
       "flyshift: RAM is full: less than flyshift_min_stack bytes are left for the stack")

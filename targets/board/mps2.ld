/* Memory of the MPS2 FPGA images AN386 (Cortex-M4) and AN500 (Cortex-M7) as qemu models them:
 * 4 MiB ZBT SSRAM1 at 0 holds the code (the "flash" of a real board), 4 MiB ZBT SSRAM2/3 at
 * 0x20000000 the data. No heap: nothing here defines one, and nothing provides _sbrk. */
MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(tsr_board_reset)

SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > CODE

  /* Unwind tables: with -fno-exceptions only libgcc's own (the EABI demands the sections). */
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE

  .data : ALIGN(8)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(8);
    __data_end = .;
  } > RAM AT > CODE
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(8)
  {
    __bss_start = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } > RAM

  .stack (NOLOAD) : ALIGN(8)
  {
    __stack_bottom = .;
    . += 64K;  /* a number, not a symbol: objdump would name code addresses after it */
    __stack_top = .;
  } > RAM
}

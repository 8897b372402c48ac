/* The firmware image: the budget of a small Cortex-M4F (issue 7: flash <= 64 KiB, RAM <=
 * 16 KiB including the stack), placed in the mps2-an386's SSRAM so QEMU runs it too. The
 * linker fails ("region FLASH overflowed", "RAM is full") when the firmware outgrows it. */
MEMORY
{
  FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 64K
  RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 16K
}
flyshift_min_stack = 4K;
INCLUDE sections.ld

/* The PIL image: the firmware plus its test harness (input and output buffers), in the
 * mps2-an386's 4 MiB code SSRAM and 4 MiB data SSRAM. */
MEMORY
{
  FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 4M
}
flyshift_min_stack = 8K;
INCLUDE sections.ld

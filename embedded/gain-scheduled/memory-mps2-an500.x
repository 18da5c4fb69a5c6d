/* QEMU's mps2-an500 (Cortex-M7): code in ZBT SSRAM1 at 0x0, data in ZBT SSRAM2/3 at
   0x20000000 (4 MiB each; the first 128 KiB of the latter are used, as on an STM32F7). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4096K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}

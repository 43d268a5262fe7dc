/* QEMU's mps2-an386 (Cortex-M4F, AN386 FPGA image): ZBT SSRAM1 holds the code, ZBT SSRAM2/3
 * the data. QEMU loads the ELF into SSRAM1 and boots from the vector table at 0x00000000. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}

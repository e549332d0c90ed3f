/* STM32F405RG/VG: 1 MiB flash at 0x08000000 in sectors of 16,16,16,16,64,128,...,128 KiB;
 * 112 + 16 KiB SRAM at 0x20000000 (DMA-capable) and 64 KiB CCM at 0x10000000 (CPU only).
 * The image lives in sectors 0..3 (64 KiB, the flash budget). The version record sits at a fixed
 * offset 0x200, right after the 392-byte vector table, where a flasher finds it in the .bin. */
ENTRY(reset_handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
  SRAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  CCM   (rw)  : ORIGIN = 0x10000000, LENGTH = 64K
}

STACK_SIZE = 4K;

SECTIONS
{
  /* The zero fill up to the record belongs to this section, so an .elf loaded by a debugger
   * writes the same bytes as the .bin and the image CRC holds either way. */
  .isr_vector ORIGIN(FLASH) :
  {
    KEEP(*(.isr_vector))
    . = 0x200;
  } > FLASH =0x00

  .build_info ORIGIN(FLASH) + 0x200 :
  {
    KEEP(*(.build_info))
  } > FLASH
  ASSERT(ADDR(.build_info) - ORIGIN(FLASH) == 0x200, "version record must be at image + 0x200")
  ASSERT(SIZEOF(.build_info) == 128, "version record must be 128 bytes")

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx :
  {
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
  } > FLASH

  /* Initialised data: stored in flash, copied to SRAM by reset_handler. */
  _sidata = LOADADDR(.data);
  .data : ALIGN(4)
  {
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > SRAM AT > FLASH

  .bss (NOLOAD) : ALIGN(4)
  {
    _sbss = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > SRAM

  /* Survives a software reset: bootloader request and hard-fault record. */
  .noinit (NOLOAD) : ALIGN(4)
  {
    *(.noinit .noinit.*)
    . = ALIGN(4);
  } > SRAM

  .stack (NOLOAD) : ALIGN(8)
  {
    . += STACK_SIZE;
    _estack = .;
  } > SRAM

  /* Everything in the image ends here; tools/stamp_image.py checks the .bin against it. */
  _image_end = LOADADDR(.data) + SIZEOF(.data);

  /DISCARD/ : { *(.ARM.attributes.discard) }
}

/* Jump to the system bootloader at 0x1FFF0000 (AN2606 "STM32F40xxx/41xxx"). */
#include "bootloader.h"

#include <stdint.h>

#include "stm32f405_regs.h"

#define SYSTEM_MEMORY_BASE 0x1FFF0000u
#define BOOTLOADER_REQUEST_MAGIC 0xB007B007u

/* .noinit is neither copied nor zeroed by the reset handler, so it survives a software reset. */
__attribute__((section(".noinit"))) static volatile uint32_t bootloader_request;

void bootloader_request_and_reset(void) {
  bootloader_request = BOOTLOADER_REQUEST_MAGIC;
  __asm volatile("dsb" ::: "memory");
  SCB->AIRCR = SCB_AIRCR_VECTKEY | SCB_AIRCR_SYSRESETREQ;
  for (;;) {
  }
}

void bootloader_enter_if_requested(void) {
  if (bootloader_request != BOOTLOADER_REQUEST_MAGIC) return;
  bootloader_request = 0;

  RCC->APB2ENR |= RCC_APB2ENR_SYSCFGEN;
  (void)RCC->APB2ENR;
  SYSCFG->MEMRMP = SYSCFG_MEMRMP_SYSTEM_FLASH; /* system memory aliased at 0 as after BOOT0 */

  const volatile uint32_t *rom = (const volatile uint32_t *)SYSTEM_MEMORY_BASE;
  const uint32_t rom_stack = rom[0];
  const uint32_t rom_entry = rom[1];
  __asm volatile("msr msp, %0\n bx %1" ::"r"(rom_stack), "r"(rom_entry) : "memory");
  __builtin_unreachable();
}
